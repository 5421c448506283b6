# Visual front-end: ORB-style features (our own implementation, allocation-free), stereo points,
# keyframe feature storage, loop-closure verification. Uses no OpenCV (its sources include no
# OpenCV header), so it does not link it: the engine side cross-builds without OpenCV.
add_library(sae_algos_perception STATIC keyframe_features.cpp feature_extractor.cpp
  stereo_matcher.cpp feature_store.cpp feature_store_io.cpp loop_closure.cpp keyframe_perception.cpp)
target_link_libraries(sae_algos_perception PUBLIC sae_hal sae_algos_mapping Eigen3::Eigen)
