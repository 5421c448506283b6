# Visual front-end: ORB features, stereo points, keyframe feature storage, loop-closure
# verification. The only library that links OpenCV (core, features2d, calib3d, imgproc; never
# imgcodecs).
add_library(sae_algos_perception STATIC keyframe_features.cpp feature_extractor.cpp
  stereo_matcher.cpp feature_store.cpp feature_store_io.cpp loop_closure.cpp keyframe_perception.cpp)
target_link_libraries(sae_algos_perception PUBLIC sae_hal sae_algos_mapping Eigen3::Eigen
  opencv_core opencv_features2d opencv_calib3d opencv_imgproc)
target_include_directories(sae_algos_perception SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
