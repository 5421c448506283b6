add_library(sae_fsm INTERFACE)
target_link_libraries(sae_fsm INTERFACE sae_algos)
