add_library(sae_hal STATIC core/status.cpp)
target_link_libraries(sae_hal PUBLIC sae_build_flags)
