# The dependency rule, checked on every build (the target check_layers): hal <- algos <- fsm <-
# engine <- platform, tools. A file may include the project's headers only from its own layer and
# those below it; the engine side (hal, algos, fsm, engine, platform/qcs605, platform/replay,
# platform/files) includes no OpenCV, so it cross-builds with Eigen and the standard library.
# Run: cmake -DSOURCE_DIR=<tree> -P cmake/check_layers.cmake (exits non-zero, listing every
# violation as file:line, when the rule is broken).
cmake_policy(SET CMP0007 NEW)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: SOURCE_DIR is not set")
endif()

# Layer -> the top folders its files may include from.
set(allowed_hal "hal")
set(allowed_algos "hal;algos")
set(allowed_fsm "hal;algos;fsm")
set(allowed_engine "hal;algos;fsm;engine")
set(allowed_platform "hal;algos;fsm;engine;platform")
set(allowed_tools "hal;algos;fsm;engine;platform;tools")
set(engine_side "hal;algos;fsm;engine;platform/qcs605;platform/replay;platform/files")
# The benchmarks run the tests' synthetic pose graphs (tests/test_slam_synthetic.hpp).
set(allowed_tools_bench "tests")

set(violations "")
foreach(layer hal algos fsm engine platform tools)
  file(GLOB_RECURSE sources RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/${layer}/*.cpp
       ${SOURCE_DIR}/${layer}/*.hpp)
  foreach(source IN LISTS sources)
    set(opencv_refused FALSE)
    foreach(side IN LISTS engine_side)
      string(FIND "${source}" "${side}/" at)
      if(at EQUAL 0)
        set(opencv_refused TRUE)
      endif()
    endforeach()
    file(STRINGS ${SOURCE_DIR}/${source} lines REGEX "^#include ")
    file(READ ${SOURCE_DIR}/${source} text)
    foreach(line IN LISTS lines)
      set(bad "")
      if(line MATCHES "^#include \"([a-z_]+)/")
        list(FIND allowed_${layer} "${CMAKE_MATCH_1}" found)
        string(FIND "${source}" "tools/bench/" in_bench)
        if(in_bench EQUAL 0)
          list(FIND allowed_tools_bench "${CMAKE_MATCH_1}" bench_found)
          if(NOT bench_found EQUAL -1)
            set(found ${bench_found})
          endif()
        endif()
        if(found EQUAL -1)
          set(bad "${layer}/ may not include ${CMAKE_MATCH_1}/")
        endif()
      elseif(opencv_refused AND line MATCHES "^#include <opencv")
        set(bad "the engine side may not include OpenCV")
      endif()
      if(bad)
        # The line's number: the newlines before its first appearance, plus one.
        string(FIND "${text}" "${line}" offset)
        string(SUBSTRING "${text}" 0 ${offset} before)
        string(REGEX MATCHALL "\n" newlines "${before}")
        list(LENGTH newlines number)
        math(EXPR number "${number} + 1")
        string(APPEND violations "  ${source}:${number}: ${line} (${bad})\n")
      endif()
    endforeach()
  endforeach()
endforeach()
if(violations)
  message(FATAL_ERROR "the dependency rule hal <- algos <- fsm <- engine <- platform, tools is "
                      "broken:\n${violations}")
endif()
