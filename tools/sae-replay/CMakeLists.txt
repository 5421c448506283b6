add_executable(sae-replay main.cpp)
# The engine side only (no simulator): what a desk or CI machine needs to replay a device log.
target_link_libraries(sae-replay PRIVATE sae_tools_replay)
