# Record and replay: the log format, the recording HAL around any backend and the replay HAL.
# Standard library only (with the engine it wraps), so it cross-builds with the device backend.
add_library(sae_platform_replay STATIC crc32c.cpp log_format.cpp log_reader.cpp record_ring.cpp
  recording_hal.cpp replay_hal.cpp build_info.cpp)
target_link_libraries(sae_platform_replay PUBLIC sae_engine sae_hal)

# The build record: the commit at configure time, the compiler, the target and the flags.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  OUTPUT_VARIABLE SAE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SAE_GIT_COMMIT)
  set(SAE_GIT_COMMIT "unknown")
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" SAE_BUILD_TYPE_UPPER)
set_source_files_properties(build_info.cpp PROPERTIES COMPILE_DEFINITIONS
  "SAE_BUILD_COMMIT=\"${SAE_GIT_COMMIT}\";SAE_BUILD_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\";SAE_BUILD_TARGET=\"${CMAKE_SYSTEM_PROCESSOR}\";SAE_BUILD_FLAGS=\"${CMAKE_BUILD_TYPE}: ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${SAE_BUILD_TYPE_UPPER}} -ffp-contract=off -fno-fast-math\"")
