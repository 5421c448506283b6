# The episode logic is a library so that tests can check it without running simulations.
add_library(sae_eval_core STATIC episodes.cpp report.cpp fault_sweep.cpp)
target_link_libraries(sae_eval_core PUBLIC sae_tools_common)
add_executable(sae-eval main.cpp)
target_link_libraries(sae-eval PRIVATE sae_eval_core)
