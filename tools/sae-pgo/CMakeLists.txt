add_executable(sae-pgo main.cpp)
target_link_libraries(sae-pgo PRIVATE sae_all sae_tools_cli)
