# One library per algorithm family; sae_algos is the folder's umbrella target. None links
# OpenCV (the engine side cross-builds with Eigen and the standard library only).
add_subdirectory(estimation)
add_subdirectory(geometry)
add_subdirectory(map_file)
add_subdirectory(mapping)
add_subdirectory(motion)
add_subdirectory(perception)
add_subdirectory(planning)
add_subdirectory(slam)

add_library(sae_algos INTERFACE)
target_link_libraries(sae_algos INTERFACE sae_algos_estimation sae_algos_geometry sae_algos_map_file sae_algos_mapping sae_algos_motion sae_algos_perception sae_algos_planning
  sae_algos_slam)
