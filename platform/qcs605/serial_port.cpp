#include "platform/qcs605/serial_port.hpp"

#include <fcntl.h>

#include <cerrno>

namespace sae::qcs605 {

speed_t baud_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    default:
      return 0;
  }
}

Status SerialPort::open(const std::string& device, int baud) {
  close();
  const speed_t speed = baud_constant(baud);
  if (speed == 0)
    return Status::error(device + ": baud rate " + std::to_string(baud) +
                         " is not one of 9600 ... 1000000");
  fd_ = kernel_.open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd_ < 0) {
    const int error = fd_;
    fd_ = -1;
    return Status::error(device + ": cannot open: " + errno_text(error));
  }
  termios t{};
  int r = kernel_.tcgetattr(fd_, t);
  if (r < 0) {
    close();
    return Status::error(device + ": not a serial line (tcgetattr: " + errno_text(r) + ")");
  }
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  // Non-blocking reads return what is there at once.
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  r = kernel_.tcsetattr(fd_, t);
  if (r < 0) {
    close();
    return Status::error(device + ": cannot set raw mode at " + std::to_string(baud) +
                         " baud: " + errno_text(r));
  }
  return Status::ok();
}

void SerialPort::close() {
  if (fd_ >= 0) kernel_.close(fd_);
  fd_ = -1;
}

long SerialPort::read(void* buffer, std::size_t bytes) {
  if (fd_ < 0) return -EBADF;
  const long got = kernel_.read(fd_, buffer, bytes);
  return got == -EAGAIN ? 0 : got;
}

long SerialPort::write(const void* buffer, std::size_t bytes) {
  if (fd_ < 0) return -EBADF;
  const long put = kernel_.write(fd_, buffer, bytes);
  return put == -EAGAIN ? 0 : put;
}

}  // namespace sae::qcs605
