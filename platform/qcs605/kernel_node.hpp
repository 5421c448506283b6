#pragma once
// What a driver of one device node holds: the kernel it reaches the node through and the node's
// descriptor. Not copyable, as the descriptor is the driver's own to close.
#include "platform/qcs605/kernel.hpp"

namespace sae::qcs605 {

class KernelNode {
 public:
  explicit KernelNode(Kernel& kernel) : kernel_(kernel) {}
  KernelNode(const KernelNode&) = delete;
  KernelNode& operator=(const KernelNode&) = delete;

 protected:
  ~KernelNode() = default;

  Kernel& kernel_;
  int fd_ = -1;  // -1 while the node is closed
};

}  // namespace sae::qcs605
