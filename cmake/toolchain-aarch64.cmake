# Cross-compiling for the QCS605 (aarch64 Linux) with Debian's g++-aarch64-linux-gnu, tuned for
# its big.LITTLE cores (2 x Cortex-A75 + 6 x Cortex-A55). Tests and tools run under qemu-user.
# Determinism does not depend on the tuning: -ffp-contract=off (sae_build_flags) keeps fused
# multiply-adds out, so x86 and aarch64 give the same bits.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a75.cortex-a55")

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
# Eigen and Catch2 are header-only: their CMake packages on the build machine serve any target.
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
