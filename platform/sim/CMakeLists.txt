add_library(sae_platform_sim STATIC world.cpp world_loaders.cpp home_generator.cpp sim_backend.cpp
  fault_model.cpp)
target_link_libraries(sae_platform_sim PUBLIC sae_hal sae_algos)
target_sources(sae_platform_sim PRIVATE stereo_renderer.cpp textures.cpp)
