#pragma once
// The kernel sae-run's drivers reach the devices through. sae-run links the real one
// (device_kernel.cpp: LinuxKernel, every call the system call); the signal-stop test links a
// stand-in instead (tests/qcs605/stand_in_kernel.cpp: fake V4L2 nodes, everything else real), so
// the program runs end to end without cameras. A link-time seam: the real program contains no
// fake code and has no switch to select one.
#include <memory>

#include "platform/qcs605/board.hpp"
#include "platform/qcs605/kernel.hpp"

namespace sae::tools {

std::unique_ptr<qcs605::Kernel> make_device_kernel(const qcs605::BoardConfig& board);

}  // namespace sae::tools
