# SLAM back-end: pose graph, optimiser, graph files, marginals, and the stage the engine runs
# (slam_backend). Depends on hal, Eigen and, for the stage, algos/mapping.
add_library(sae_algos_slam STATIC pose_graph.cpp optimizer.cpp edge_cost.cpp initial_guess.cpp graph_connectivity.cpp graph_io.cpp marginals.cpp block_ldlt.cpp
  block_ordering.cpp restarting_optimizer.cpp slam_backend.cpp)
# The back-end stage (slam_backend) builds its graph from the mapping module's keyframes and grid.
target_link_libraries(sae_algos_slam PUBLIC sae_algos_mapping sae_hal Eigen3::Eigen)
