# The saved-map file: its format, writer and reader, over the grid and keyframes (algos/mapping),
# the pose graph (algos/slam) and the keyframe features (algos/perception).
add_library(sae_algos_map_file STATIC crc32.cpp map_bytes.cpp section_framing.cpp grid_section.cpp
  keyframe_section.cpp graph_section.cpp feature_section.cpp loaded_map_capacities.cpp
  saved_map.cpp loaded_map.cpp)
target_link_libraries(sae_algos_map_file PUBLIC sae_hal sae_algos_mapping sae_algos_slam
  sae_algos_perception Eigen3::Eigen)
