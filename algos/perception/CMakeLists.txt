# Visual front-end: ORB-style features (our own implementation, allocation-free), stereo points,
# keyframe feature storage, loop-closure verification. Uses no OpenCV (its sources include no
# OpenCV header), so it does not link it: the engine side cross-builds without OpenCV.
add_library(sae_algos_perception STATIC keyframe_features.cpp feature_extractor.cpp
  stereo_matcher.cpp feature_store.cpp feature_store_io.cpp loop_closure.cpp keyframe_perception.cpp
  visual_frontend.cpp map_relocaliser.cpp)
# The visual front-end stage (visual_frontend, map_relocaliser) hands its closures to the pose
# graph and reads keyframe uncertainty from it (algos/slam).
target_link_libraries(sae_algos_perception PUBLIC sae_hal sae_algos_mapping sae_algos_slam
  Eigen3::Eigen)
