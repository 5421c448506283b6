cmake_minimum_required(VERSION 3.25)
project(sae VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every program (tools, tests, benchmarks) lands in build/<preset>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SAE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SAE_BUILD_FUZZERS "Build libFuzzer harnesses (needs clang)" OFF)
option(SAE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SAE_BUILD_BENCHMARKS "Build the benchmark programs" ON)
# The engine side only (hal, algos, fsm, engine, platform/qcs605, sae-run) and the tests that need
# nothing else: no OpenCV, no simulator. The cross-aarch64 preset builds this.
option(SAE_ENGINE_ONLY "Build only the engine side and its tests (no OpenCV, no simulator)" OFF)

# Replayed code must give the same bits on x86 and AArch64: no fused multiply-add, no fast-math.
add_library(sae_build_flags INTERFACE)
target_compile_options(sae_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Werror
  -ffp-contract=off -fno-fast-math)
target_include_directories(sae_build_flags INTERFACE ${PROJECT_SOURCE_DIR})
# Descriptor matching is popcount-bound; every x86-64 CPU since 2008 has POPCNT (AArch64 has CNT
# in its base ISA). Integer only, so the results are the same bits either way.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_compile_options(sae_build_flags INTERFACE -mpopcnt)
endif()
# Eigen's vectorised code is not the same arithmetic everywhere: its NEON multiply-add is fused and
# its packet reductions sum in another order, so aarch64 and x86 disagreed in the last bits of the
# pose-graph optimiser (engine/libm.md). Scalar Eigen gives the same bits on both. Every target
# gets it (it changes Eigen's alignment, so all code must agree).
target_compile_definitions(sae_build_flags INTERFACE EIGEN_DONT_VECTORIZE)
if(SAE_SANITIZE)
  target_compile_options(sae_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=all)
  target_link_options(sae_build_flags INTERFACE -fsanitize=address,undefined)
  # gcc's flow analysis under the sanitizers reports maybe-uninitialized inside libstdc++'s <regex>
  # (pulled in by Catch2): a known false positive, not an error in our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(sae_build_flags INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()

if(SAE_BUILD_FUZZERS)
  # Every library is built with libFuzzer's coverage instrumentation (the harnesses alone link
  # the fuzzer runtime), so the fuzzers are guided by the code under test, not only by their own
  # few lines; and with the sanitizers, so a bad access in a library stops the run.
  target_compile_options(sae_build_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined
    -fno-omit-frame-pointer)
  target_link_options(sae_build_flags INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(NOT SAE_ENGINE_ONLY)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
endif()

# The dependency rule (hal <- algos <- fsm <- engine <- platform, tools; no OpenCV on the engine
# side), checked on every build: a header included against it fails the build, naming file:line.
add_custom_target(check_layers ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P
          ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "Checking the dependency rule between the top folders" VERBATIM)
add_subdirectory(hal)
add_subdirectory(algos)
add_subdirectory(fsm)
add_subdirectory(engine)
add_subdirectory(platform)
add_subdirectory(tools)
if(SAE_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(CTest)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NOT SAE_ENGINE_ONLY)
  add_subdirectory(fuzz)
endif()
include(cmake/install.cmake)
