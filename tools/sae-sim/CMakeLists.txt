add_executable(sae-sim main.cpp navigation.cpp)
target_link_libraries(sae-sim PRIVATE sae_tools_common)
