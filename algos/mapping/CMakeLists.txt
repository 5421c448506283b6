add_library(sae_algos_mapping STATIC occupancy_grid.cpp scan.cpp scan_agreement.cpp keyframe_store.cpp)
target_link_libraries(sae_algos_mapping PUBLIC sae_hal)
