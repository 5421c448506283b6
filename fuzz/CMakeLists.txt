# Each fuzz/fuzz_*.cpp defines LLVMFuzzerTestOneInput. With SAE_BUILD_FUZZERS (clang) it becomes a
# libFuzzer binary; otherwise (gcc, tests on) it links replay_main.cpp and replays its seed corpus
# fuzz/corpus/<name>/ as a ctest test.
file(GLOB SAE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${SAE_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  # Harnesses of the tools' readers link the tools' libraries as well.
  set(libraries sae_all)
  if(name STREQUAL "fuzz_results_line")
    set(libraries sae_eval_core)
  endif()
  # The saved-map reader (algos/map_file) and the engine's capacities that size a map opened as
  # sae-sim does: no simulator or tool library to build for them.
  if(name STREQUAL "fuzz_saved_map" OR name STREQUAL "fuzz_saved_map_file")
    set(libraries sae_engine)
  endif()
  # The run settings are the tools' (the engine's and the SAE mission's keys).
  if(name STREQUAL "fuzz_settings")
    set(libraries sae_tools_run)
  endif()
  # The whole engine counts its tick loop's allocations with the counting operator new; not in
  # the gcc sanitizer build, where (as for tests/alloc) the allocation tests are left out.
  if(name STREQUAL "fuzz_engine" AND (SAE_BUILD_FUZZERS OR NOT SAE_SANITIZE))
    set(libraries sae_all sae_counting_new)
  endif()
  if(SAE_BUILD_FUZZERS)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${libraries})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  elseif(SAE_BUILD_TESTS)
    add_executable(${name}_replay ${src} replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${libraries})
    add_test(NAME ${name}_replay COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
endforeach()
