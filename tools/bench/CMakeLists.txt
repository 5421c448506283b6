file(GLOB SAE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${SAE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} support.cpp)
  target_link_libraries(${name} PRIVATE sae_all sae_tools_common sae_counting_new)
  target_compile_definitions(${name} PRIVATE
    SAE_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    SAE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
