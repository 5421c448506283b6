# Golden logs (tests/golden/): each replayed bit-exactly by sae-replay against its blessed line;
# tests/golden/bless.sh re-records them when a change of behaviour is meant. In the engine-side
# (cross) build they replay under the emulator: the same bits on aarch64.
# The dependency rule's checker (cmake/check_layers.cmake, run by every build on the tree) finds
# the violations planted in tests/layers/: an include upward and OpenCV on the engine side.
function(sae_add_layer_rule_test)
  add_test(NAME dependency_rule_checker COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/layers -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
  set_tests_properties(dependency_rule_checker PROPERTIES PASS_REGULAR_EXPRESSION
    "algos/upward.cpp:5: #include \"engine/engine.hpp\" \\(algos/ may not include engine/\\).*fsm/planners/upward.hpp:2: #include \"fsm/missions/sae_options.hpp\" \\(fsm/planners/ may not include fsm/missions/\\).*fsm/upward.hpp:2: #include \"platform/sim/world.hpp\" \\(fsm/ may not include platform/\\).*engine/with_opencv.hpp:3: #include <opencv2/core.hpp> \\(the engine side may not include OpenCV\\).*platform/qcs605/upward.cpp:4: #include \"platform/sim/world.hpp\" \\(platform/qcs605/ may not include platform/sim/\\).*platform/qcs605/upward.cpp:5: +# +include \"opencv2/core.hpp\" \\(the engine side may not include OpenCV\\)")
endfunction()

# One Catch2 executable and its ctest test from `src`, linked to `catch_main` and, for an
# allocation test (alloc_*), to the counting operator new; the test's name is set in `name_out`.
function(sae_add_catch_test src catch_main name_out)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${catch_main})
  if(name MATCHES "^alloc_")
    target_link_libraries(${name} PRIVATE sae_counting_new)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set(${name_out} ${name} PARENT_SCOPE)
endfunction()

function(sae_add_golden_tests)
file(GLOB SAE_GOLDEN_LOGS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/golden/*.log.tar.xz)
foreach(archive ${SAE_GOLDEN_LOGS})
  get_filename_component(file ${archive} NAME)
  string(REPLACE ".log.tar.xz" "" name ${file})
  add_test(NAME golden_${name} COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:sae-replay>
    -DARCHIVE=${archive} -DNAME=${name} -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/golden/${name}.expected
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/golden/${name} "-DEMULATOR=${CMAKE_CROSSCOMPILING_EMULATOR}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/golden/replay_golden.cmake)
  set_tests_properties(golden_${name} PROPERTIES LABELS golden)
  # Again with glibc's baseline (non-FMA) variants of its math functions: the engine side calls
  # none of them (engine/libm.md), so the bits must not change. x86 glibc only.
  if(NOT CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
    add_test(NAME golden_${name}_without_fma COMMAND ${CMAKE_COMMAND} -DREPLAY=$<TARGET_FILE:sae-replay>
      -DARCHIVE=${archive} -DNAME=${name} -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/golden/${name}.expected
      -DWORK=${CMAKE_CURRENT_BINARY_DIR}/golden/${name}_without_fma "-DEMULATOR="
      -P ${CMAKE_CURRENT_SOURCE_DIR}/golden/replay_golden.cmake)
    set_tests_properties(golden_${name}_without_fma PROPERTIES LABELS golden
      ENVIRONMENT "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4")
  endif()
endforeach()
endfunction()

# The engine-side build (SAE_ENGINE_ONLY, e.g. the cross-aarch64 preset under qemu): the tests
# whose sources use no simulator, no tool library and no OpenCV, with a Catch2 main of their own.
# Catch2 is reached through a folder holding only its headers: its package points at /usr/include,
# which must not come before a cross compiler's own system headers.
if(SAE_ENGINE_ONLY)
  get_target_property(catch_include Catch2::Catch2 INTERFACE_INCLUDE_DIRECTORIES)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/catch2-include)
  file(CREATE_LINK ${catch_include}/catch2 ${CMAKE_CURRENT_BINARY_DIR}/catch2-include/catch2
       SYMBOLIC)
  add_library(sae_catch_main_engine STATIC catch_main.cpp)
  target_include_directories(sae_catch_main_engine SYSTEM PUBLIC
    ${CMAKE_CURRENT_BINARY_DIR}/catch2-include)
  target_link_libraries(sae_catch_main_engine PUBLIC sae_engine sae_fsm sae_algos
    sae_platform_qcs605 sae_platform_replay sae_hal)
  target_compile_definitions(sae_catch_main_engine PUBLIC SAE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  file(GLOB SAE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  set(SAE_ALLOC_TEST_SOURCES "")
  if(NOT SAE_SANITIZE)
    file(GLOB SAE_ALLOC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alloc/alloc_*.cpp)
  endif()
  foreach(src ${SAE_TEST_SOURCES} ${SAE_ALLOC_TEST_SOURCES})
    file(STRINGS ${src} off_engine_side
      REGEX "#include [<\"](platform/sim/|tools/|tests/support|tests/engine_fixture|opencv)")
    if(off_engine_side)
      continue()
    endif()
    sae_add_catch_test(${src} sae_catch_main_engine name)
  endforeach()
  sae_add_golden_tests()
  sae_add_layer_rule_test()
  return()
endif()

# Every tests/test_*.cpp is one Catch2 executable and one ctest test. Tests that read
# ../shared/data skip with a message when it is absent: the executable exits 77, which ctest
# reports as skipped (SKIP_RETURN_CODE); with SAE_REQUIRE_SHARED_DATA=1 in the environment (CI
# sets it when the data is there) a missing file fails instead (README.md in this folder).
add_library(sae_catch_main STATIC catch_main_skips.cpp support.cpp)
target_link_libraries(sae_catch_main PUBLIC Catch2::Catch2 sae_all sae_tools_common)
target_compile_definitions(sae_catch_main PUBLIC
  SAE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  SAE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SAE_TOOLS_DIR="${PROJECT_BINARY_DIR}/bin")

# sae-run with its kernel replaced by a stand-in (fake V4L2 nodes, the rest real), for
# test_sae_run_signals: the device program end to end without cameras.
add_executable(sae-run-stand-in ${PROJECT_SOURCE_DIR}/tools/sae-run/main.cpp qcs605/stand_in_kernel.cpp)
target_link_libraries(sae-run-stand-in PRIVATE sae_tools_run sae_platform_qcs605 sae_run_device_log)

file(GLOB SAE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${SAE_TEST_SOURCES})
  sae_add_catch_test(${src} sae_catch_main name)
  if(name STREQUAL "test_sae_eval_navigation")
    target_link_libraries(${name} PRIVATE sae_eval_core)
  endif()
  if(name STREQUAL "test_sae_eval" OR name STREQUAL "test_fault_sweep")
    target_link_libraries(${name} PRIVATE sae_eval_core)
    add_dependencies(${name} sae-eval sae-sim)
  endif()
  if(name STREQUAL "test_slam_datasets")
    add_dependencies(${name} sae-pgo)
  endif()
  if(name STREQUAL "test_qcs605_recording")
    target_link_libraries(${name} PRIVATE sae_run_device_log)
    add_dependencies(${name} sae-replay)
  endif()
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  if(name STREQUAL "test_slam_graph_io")
    add_dependencies(${name} sae-pgo)
  endif()
  if(name STREQUAL "test_support")
    add_dependencies(${name} test_sim_world)
  endif()
  if(name STREQUAL "test_sae_run_signals")
    add_dependencies(${name} sae-run-stand-in)
  endif()
  # Whole explorations (test_*_integration): minutes of simulated time each, run in the release
  # build; the sanitizer build leaves them out (ctest -LE integration) to stay within CI time.
  if(name MATCHES "_integration$")
    set_tests_properties(${name} PROPERTIES LABELS integration)
  endif()
endforeach()

# sae-eval's scale-out recipes (tools/sae-eval/scale-out: the Slurm job array and the Kubernetes
# Indexed Job), run here with a stand-in sbatch and the manifest's pod commands, their merged
# results checked against an unsharded run (scale_out/test_scale_out.py; about 15 s).
find_program(SAE_PYTHON3 python3)
if(SAE_PYTHON3)
  add_test(NAME sae_eval_scale_out COMMAND ${SAE_PYTHON3}
    ${CMAKE_CURRENT_SOURCE_DIR}/scale_out/test_scale_out.py $<TARGET_FILE_DIR:sae-eval>
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/scale_out)
  set_tests_properties(sae_eval_scale_out PROPERTIES SKIP_RETURN_CODE 77)
else()
  message(WARNING "python3 not found: the scale-out test is not built (tools/setup-debian.sh installs it)")
endif()

# The allocation-counting tests replace the global operator new; malloc interposers fight
# AddressSanitizer, so they are built only without sanitizers.
if(NOT SAE_SANITIZE)
  file(GLOB SAE_ALLOC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/alloc/alloc_*.cpp)
  foreach(src ${SAE_ALLOC_TEST_SOURCES})
    sae_add_catch_test(${src} sae_catch_main name)
    if(name STREQUAL "alloc_qcs605_end_to_end")
      target_link_libraries(${name} PRIVATE sae_run_device_log)
    endif()
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

sae_add_golden_tests()
sae_add_layer_rule_test()

# The engine-side libraries call no C library function that is inexact by definition (sin, log,
# ...: they call hal/support/deterministic_math.hpp's instead): nm over the built libraries.
find_program(SAE_NM nm)
if(SAE_NM)
  add_test(NAME engine_libm_calls_exact COMMAND bash ${PROJECT_SOURCE_DIR}/tools/sae-replay/libm-calls.sh
    --check ${PROJECT_BINARY_DIR})
endif()
