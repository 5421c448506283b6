# Shared by the tools. sae_tools_run: what every tool that runs the engine needs, simulated or on
# the device (settings, output files, JSON); standard library only, so the device tool links no
# OpenCV. sae_tools_common: scoring against simulator ground truth and the map picture; only
# OpenCV's core and imgproc (drawing); PNG files are written with zlib directly, because
# OpenCV's image codecs pull in ~140 shared libraries and ~50 MB of resident memory.
add_library(sae_tools_run STATIC settings.cpp run_files.cpp success_rule.cpp)
target_link_libraries(sae_tools_run PUBLIC sae_engine sae_fsm sae_algos sae_hal)
# sae_tools_replay: a replay log's configuration and mission rebuilt (sae-replay, bench_replay).
add_library(sae_tools_replay STATIC replay_setup.cpp)
target_link_libraries(sae_tools_replay PUBLIC sae_tools_run sae_platform_replay)
if(SAE_ENGINE_ONLY)
  return()
endif()
find_package(ZLIB REQUIRED)
add_library(sae_tools_common STATIC scoring.cpp alignment.cpp outputs.cpp route.cpp png.cpp
  json_reader.cpp fault_summary.cpp)
target_link_libraries(sae_tools_common PUBLIC sae_tools_run sae_all opencv_core opencv_imgproc ZLIB::ZLIB)
target_include_directories(sae_tools_common SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
