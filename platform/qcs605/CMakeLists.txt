# The QCS605 device backend: Linux kernel interfaces (V4L2, IIO, termios) behind the HAL, every
# driver through the Kernel seam. hal and the standard library only: no OpenCV, no Eigen.
add_library(sae_platform_qcs605 STATIC
  linux_kernel.cpp
  clock.cpp
  realtime.cpp
  v4l2_capture.cpp
  depth_sensor.cpp
  stereo_camera.cpp
  iio_scan.cpp
  iio_imu.cpp
  mcu_protocol.cpp
  serial_port.cpp
  mcu_clock.cpp
  base_drive.cpp
  board.cpp
  backend.cpp
)
target_link_libraries(sae_platform_qcs605 PUBLIC sae_hal)
