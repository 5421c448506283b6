if(NOT SAE_ENGINE_ONLY)
  add_subdirectory(sim)
endif()
add_subdirectory(qcs605)
