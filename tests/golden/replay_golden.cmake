# One golden-log test (ctest golden_<name>): unpacks <name>.log.tar.xz and replays it with
# sae-replay, which must print exactly the blessed line of <name>.expected. Arguments: REPLAY,
# ARCHIVE, NAME, EXPECTED, WORK and, for a cross build, EMULATOR (e.g. qemu-aarch64).
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E tar xf "${ARCHIVE}" WORKING_DIRECTORY "${WORK}"
  RESULT_VARIABLE unpacked)
if(NOT unpacked EQUAL 0)
  message(FATAL_ERROR "${ARCHIVE}: cannot unpack (${unpacked})")
endif()
execute_process(COMMAND ${EMULATOR} "${REPLAY}" "${WORK}/${NAME}.log"
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE replayed)
file(READ "${EXPECTED}" expected)
file(REMOVE_RECURSE "${WORK}")
if(NOT replayed EQUAL 0 OR NOT out STREQUAL expected)
  message(FATAL_ERROR "golden log ${NAME}: sae-replay exited ${replayed}:\n${out}${err}"
    "expected: ${expected}"
    "If this change of behaviour is meant, re-bless: tests/golden/bless.sh (tests/README.md).")
endif()
message(STATUS "${out}${err}")
