# Visual front-end: ORB-style features (our own implementation, allocation-free), stereo points,
# keyframe feature storage, loop-closure verification. The only algos library that links OpenCV
# (core, calib3d, imgproc; never imgcodecs; features2d is no longer used).
add_library(sae_algos_perception STATIC keyframe_features.cpp feature_extractor.cpp
  stereo_matcher.cpp feature_store.cpp feature_store_io.cpp loop_closure.cpp keyframe_perception.cpp)
target_link_libraries(sae_algos_perception PUBLIC sae_hal sae_algos_mapping Eigen3::Eigen
  opencv_core opencv_calib3d opencv_imgproc)
target_include_directories(sae_algos_perception SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
