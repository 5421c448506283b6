# Sources are added here as the module grows; until then the target is header-only.
add_library(sae_algos_planning INTERFACE)
target_link_libraries(sae_algos_planning INTERFACE sae_hal Eigen3::Eigen)
