# Frontier exploration planning: costmap, frontier detection, viewpoints, A*, frontier cost,
# blacklist. One source per line so that other modules can add theirs without conflicts.
add_library(sae_algos_planning STATIC
  astar.cpp
  blacklist.cpp
  costmap.cpp
  frontier_cost.cpp
  frontier_detector.cpp
  viewpoint.cpp
)
target_link_libraries(sae_algos_planning PUBLIC sae_algos_mapping sae_hal Eigen3::Eigen)
