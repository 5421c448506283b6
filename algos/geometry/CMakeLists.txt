add_library(sae_algos_geometry STATIC orientation.cpp convex_hull.cpp)
target_link_libraries(sae_algos_geometry PUBLIC sae_hal Eigen3::Eigen)
