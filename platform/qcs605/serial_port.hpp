#pragma once
// A serial line in raw mode (no echo, no line discipline, 8N1, no flow control) opened
// non-blocking, so neither a read nor a write can stall the tick.
#include <string>

#include "hal/support/status.hpp"
#include "platform/qcs605/kernel_node.hpp"

namespace sae::qcs605 {

// The termios speed constant for a baud rate (B115200 for 115200), or 0 if there is none.
speed_t baud_constant(int baud);

class SerialPort : KernelNode {
 public:
  using KernelNode::KernelNode;
  ~SerialPort() { close(); }

  Status open(const std::string& device, int baud);
  void close();
  int fd() const { return fd_; }
  // Bytes read, 0 when nothing is waiting, or -errno.
  long read(void* buffer, std::size_t bytes);
  // Bytes written (possibly fewer than asked when the line's buffer is full), or -errno.
  long write(const void* buffer, std::size_t bytes);
};

}  // namespace sae::qcs605
