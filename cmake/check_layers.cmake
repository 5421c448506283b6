# The dependency rule, checked on every build (the target check_layers): hal <- algos <- fsm <-
# engine <- platform, tools; inside fsm/ hsm <- planners <- missions; inside platform/ each backend
# with what it may use (the device backend hal only). A file may include the project's headers only from its own layer and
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
# Inside fsm/: hsm <- planners <- missions.
set(allowed_fsm_hsm "hsm")
set(allowed_fsm_planners "hsm;planners")
set(allowed_fsm_missions "hsm;planners;missions")
# Inside platform/: each backend and library with what its README says it may use.
set(allowed_platform_qcs605 "hal;platform/qcs605")
set(allowed_platform_files "hal;platform/files")
set(allowed_platform_sim "hal;algos;platform/sim;platform/files")
set(allowed_platform_replay "hal;engine;platform/replay")
# tools/bench/ may include tests/: the benchmarks build their inputs with the tests' header-only
# fixtures (test_slam_synthetic.hpp, test_planning_grids.hpp, test_motion_support.hpp).
set(allowed_tools_bench "tests")

# A backend's or an fsm sublayer's rule: `bad` (the caller's) becomes `problem` when `target` is
# not in the list named `allowed`.
function(refuse_unless_allowed allowed target problem)
  list(FIND ${allowed} "${target}" found)
  if(found EQUAL -1)
    set(bad "${problem}" PARENT_SCOPE)
  endif()
endfunction()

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
    file(STRINGS ${SOURCE_DIR}/${source} lines REGEX "^[ \t]*#[ \t]*include[ \t]")
    file(READ ${SOURCE_DIR}/${source} text)
    foreach(line IN LISTS lines)
      set(bad "")
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]+" "#include " normal "${line}")
      if(opencv_refused AND normal MATCHES "^#include [<\"]opencv")
        set(bad "the engine side may not include OpenCV")
      elseif(normal MATCHES "^#include \"([a-z_]+)/")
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
        set(included "${CMAKE_MATCH_1}")
        if(NOT bad AND source MATCHES "^platform/([a-z_0-9]+)/")
          set(backend "${CMAKE_MATCH_1}")
          set(target "${included}")
          if(normal MATCHES "^#include \"platform/([a-z_0-9]+)/")
            set(target "platform/${CMAKE_MATCH_1}")
          endif()
          if(DEFINED allowed_platform_${backend})
            refuse_unless_allowed(allowed_platform_${backend} "${target}"
                                  "platform/${backend}/ may not include ${target}/")
          endif()
        endif()
        if(NOT bad AND included STREQUAL "fsm" AND source MATCHES "^fsm/([a-z_]+)/")
          set(sublayer "${CMAKE_MATCH_1}")
          if(DEFINED allowed_fsm_${sublayer} AND normal MATCHES "^#include \"fsm/([a-z_]+)/")
            refuse_unless_allowed(allowed_fsm_${sublayer} "${CMAKE_MATCH_1}"
                                  "fsm/${sublayer}/ may not include fsm/${CMAKE_MATCH_1}/")
          endif()
        endif()
      endif()
      if(bad)
        # The line's number: the newlines before its first appearance as a whole line, plus one.
        string(FIND "\n${text}\n" "\n${line}\n" offset)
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
