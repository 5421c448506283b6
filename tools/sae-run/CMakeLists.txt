# The device program: the engine on the QCS605 backend. No OpenCV (it cross-builds).
add_executable(sae-run main.cpp device_kernel.cpp)
target_link_libraries(sae-run PRIVATE sae_tools_run sae_platform_qcs605)
