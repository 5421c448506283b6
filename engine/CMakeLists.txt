add_library(sae_engine STATIC allocation_counter.cpp engine.cpp sae_engine.cpp exploration_mission.cpp engine_options.cpp run_settings.cpp memory_budget.cpp loaded_map_capacities.cpp
  log_histogram.cpp tick_budget.cpp tick_statistics.cpp tick_record.cpp)
target_link_libraries(sae_engine PUBLIC sae_fsm sae_algos sae_hal)

# Counting global operator new for tests and benchmarks only (never linked into products).
add_library(sae_counting_new STATIC counting_new.cpp)
target_link_libraries(sae_counting_new PUBLIC sae_build_flags)
