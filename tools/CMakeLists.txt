if(SAE_ENGINE_ONLY)
  # The engine side: the device program and the OpenCV-free part of common only.
  add_subdirectory(common)
  add_subdirectory(sae-run)
  add_subdirectory(sae-replay)  # the golden logs replay under qemu-aarch64 too
  if(SAE_BUILD_BENCHMARKS)
    add_subdirectory(bench)  # bench_replay only
  endif()
  return()
endif()
# Everything, for tools, tests and benchmarks.
add_library(sae_all INTERFACE)
target_link_libraries(sae_all INTERFACE sae_engine sae_fsm sae_algos sae_platform_sim sae_platform_qcs605 sae_platform_replay
  sae_hal)

add_subdirectory(common)

# Each tool folder holds one program; each tools/bench/bench_*.cpp is one benchmark program.
file(GLOB SAE_TOOL_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/sae-*)
foreach(dir ${SAE_TOOL_DIRS})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(SAE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
