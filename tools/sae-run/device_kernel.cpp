#include "tools/sae-run/device_kernel.hpp"

namespace sae::tools {

std::unique_ptr<qcs605::Kernel> make_device_kernel(const qcs605::BoardConfig& board) {
  return std::make_unique<qcs605::LinuxKernel>(board.sysfs_root);
}

}  // namespace sae::tools
