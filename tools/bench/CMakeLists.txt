# bench_replay: the engine fed from a replay log, engine side only (no simulator, no OpenCV), so it
# builds in the engine-side build too and runs under qemu-aarch64 in CI.
add_executable(bench_replay bench_replay.cpp support.cpp)
target_link_libraries(bench_replay PRIVATE sae_tools_replay sae_counting_new)
target_compile_definitions(bench_replay PRIVATE SAE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
if(SAE_ENGINE_ONLY)
  return()
endif()
file(GLOB SAE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
list(FILTER SAE_BENCH_SOURCES EXCLUDE REGEX "bench_replay\\.cpp$")
foreach(src ${SAE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} support.cpp)
  target_link_libraries(${name} PRIVATE sae_all sae_tools_common sae_counting_new)
  target_compile_definitions(${name} PRIVATE
    SAE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    SAE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
