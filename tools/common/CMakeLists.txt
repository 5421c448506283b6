# Shared by the tools. sae_tools_run: what every tool that runs the engine needs, simulated or on
# the device (settings, output files, JSON); standard library only, so the device tool links no
# OpenCV. sae_tools_common: scoring against simulator ground truth and the map picture; only
# OpenCV's core and imgproc (drawing); PNG files are written with zlib directly, because
# OpenCV's image codecs pull in ~140 shared libraries and ~50 MB of resident memory.
# sae_tools_cli: what every tool's command line shares: exit_codes.hpp (the one exit-status
# convention), command_line.* (a flag's value, --help, --version and an unknown flag, a refused
# command line), --version (the project version and the build type as definitions of version.cpp
# only; `git describe` from a header written at build time, cmake/git_describe.cmake) and the
# checks before a run (preflight.*). Standard library only.
set(SAE_GIT_DESCRIBE_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/sae_git_describe.h)
add_custom_target(sae_git_describe
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${SAE_GIT_DESCRIBE_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_describe.cmake
  BYPRODUCTS ${SAE_GIT_DESCRIBE_HEADER}
  COMMENT "git describe for --version")
add_library(sae_tools_cli STATIC version.cpp preflight.cpp command_line.cpp process_memory.cpp)
add_dependencies(sae_tools_cli sae_git_describe)
target_link_libraries(sae_tools_cli PUBLIC sae_hal)
set_source_files_properties(version.cpp PROPERTIES
  COMPILE_DEFINITIONS "SAE_VERSION=\"${PROJECT_VERSION}\";SAE_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\""
  INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_library(sae_tools_run STATIC settings.cpp run_files.cpp success_rule.cpp)
target_link_libraries(sae_tools_run PUBLIC sae_engine sae_fsm sae_algos sae_hal sae_tools_cli)
# sae_tools_replay: a replay log's configuration and mission rebuilt (sae-replay, bench_replay).
add_library(sae_tools_replay STATIC replay_setup.cpp)
target_link_libraries(sae_tools_replay PUBLIC sae_tools_run sae_platform_replay)
if(SAE_ENGINE_ONLY)
  return()
endif()
find_package(ZLIB REQUIRED)
add_library(sae_tools_common STATIC scoring.cpp alignment.cpp outputs.cpp route.cpp png.cpp
  map_origin.cpp fault_summary.cpp)
target_link_libraries(sae_tools_common PUBLIC sae_tools_run sae_all sae_platform_files opencv_core opencv_imgproc ZLIB::ZLIB)
target_include_directories(sae_tools_common SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
