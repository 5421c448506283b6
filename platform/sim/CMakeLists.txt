add_library(sae_platform_sim STATIC world.cpp world_loader_support.cpp ros_map_loader.cpp
  houseexpo_loader.cpp home_generator.cpp sim_backend.cpp sim_depth.cpp sim_drive.cpp sim_imu.cpp
  sim_stereo.cpp
  fault_model.cpp)
target_link_libraries(sae_platform_sim PUBLIC sae_hal sae_algos PRIVATE sae_platform_files)
target_sources(sae_platform_sim PRIVATE stereo_renderer.cpp textures.cpp)
