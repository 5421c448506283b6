add_executable(sae-sim main.cpp arguments.cpp strategies.cpp run_summary.cpp navigation.cpp)
target_link_libraries(sae-sim PRIVATE sae_tools_common)
