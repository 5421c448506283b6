# File formats the simulator and the tools both read (the JSON reader). Here, not in tools/common:
# platform/sim may not depend on tools/; and not on the engine side: it allocates freely.
add_library(sae_platform_files STATIC json_reader.cpp)
target_link_libraries(sae_platform_files PUBLIC sae_hal)
