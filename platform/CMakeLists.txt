add_subdirectory(sim)
add_subdirectory(qcs605)
