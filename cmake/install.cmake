# Install rules and the exported CMake package a firmware team consumes:
#   find_package(sae 0.1 REQUIRED)
#   target_link_libraries(firmware PRIVATE sae::engine sae::platform_qcs605)
#   #include "engine/sae_engine.hpp"   (the engine's public API; hal/ headers for backends)
# sae::engine brings sae::fsm, sae::algos (and its families) and sae::hal as static libraries; of
# their headers only the public ones are installed (below). The project's warning
# flags (-Werror and friends) stay in this build tree: hal links sae_build_flags only as a
# BUILD_INTERFACE, so the installed targets carry none of them. They do carry
# -ffp-contract=off -fno-fast-math, which every translation unit compiling the engine's inline
# code needs for bit-identical results across compilers and architectures.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SAE_INSTALLED_TARGETS sae_hal sae_algos_estimation sae_algos_geometry sae_algos_map_file
  sae_algos_mapping sae_algos_motion sae_algos_perception sae_algos_planning sae_algos_slam
  sae_algos sae_fsm sae_engine sae_platform_qcs605)
foreach(target ${SAE_INSTALLED_TARGETS})
  string(REGEX REPLACE "^sae_" "" export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
endforeach()
set(SAE_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/sae)
target_include_directories(sae_hal INTERFACE $<INSTALL_INTERFACE:${SAE_INSTALL_INCLUDEDIR}>)
target_compile_options(sae_hal INTERFACE "$<INSTALL_INTERFACE:-ffp-contract=off>"
  "$<INSTALL_INTERFACE:-fno-fast-math>")

install(TARGETS ${SAE_INSTALLED_TARGETS} EXPORT saeTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# Only the public headers: hal/ (the interfaces a backend implements), the engine's public API
# (engine/sae_engine.hpp and the value types it hands out) and the QCS605 backend's. The algorithm,
# mission and engine-internal headers are not installed, so a firmware cannot come to depend on
# them; their code is in the static libraries. Each public header reaches only these (CI's
# example-firmware step checks that the example builds against them alone).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/hal DESTINATION ${SAE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_SOURCE_DIR}/engine/sae_engine.hpp ${PROJECT_SOURCE_DIR}/engine/engine_types.hpp
  ${PROJECT_SOURCE_DIR}/engine/tick_statistics.hpp ${PROJECT_SOURCE_DIR}/engine/log_histogram.hpp
  DESTINATION ${SAE_INSTALL_INCLUDEDIR}/engine)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/platform/qcs605
  DESTINATION ${SAE_INSTALL_INCLUDEDIR}/platform FILES_MATCHING PATTERN "*.hpp"
  PATTERN boards EXCLUDE)
install(FILES ${PROJECT_SOURCE_DIR}/platform/qcs605/boards/qcs605-devkit.board
  DESTINATION ${CMAKE_INSTALL_DATADIR}/sae/boards)

set(SAE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sae)
install(EXPORT saeTargets NAMESPACE sae:: DESTINATION ${SAE_CMAKE_DIR})
file(WRITE ${PROJECT_BINARY_DIR}/saeConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
include("${CMAKE_CURRENT_LIST_DIR}/saeTargets.cmake")
check_required_components(sae)
]=])
configure_package_config_file(${PROJECT_BINARY_DIR}/saeConfig.cmake.in
  ${PROJECT_BINARY_DIR}/saeConfig.cmake INSTALL_DESTINATION ${SAE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/saeConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/saeConfig.cmake ${PROJECT_BINARY_DIR}/saeConfigVersion.cmake
  DESTINATION ${SAE_CMAKE_DIR})
