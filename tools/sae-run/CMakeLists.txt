# The device program: the engine on the QCS605 backend. No OpenCV (it cross-builds).
# sae_run_device_log: --record's ring size and log metadata, shared with the recording test.
add_library(sae_run_device_log STATIC device_log.cpp)
target_link_libraries(sae_run_device_log PUBLIC sae_platform_replay sae_platform_qcs605 sae_fsm
  sae_engine)
add_executable(sae-run main.cpp device_kernel.cpp)
target_link_libraries(sae-run PRIVATE sae_tools_run sae_platform_qcs605 sae_run_device_log)
