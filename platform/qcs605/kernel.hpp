#pragma once
// The one door from the QCS605 drivers to the Linux kernel. Every driver in this folder reaches
// the kernel only through a Kernel, so that a test can stand in for the kernel (a fake V4L2
// device, a sysfs tree in a temporary folder, a pty for the serial line) and no driver needs
// hardware to be exercised.
//
// The calls are shaped like the system calls they stand for, with one difference: a failure is
// returned as a negative errno value instead of -1 plus errno, so a fake never has to set a
// thread-local variable and a driver never reads a stale one.
#include <poll.h>
#include <sched.h>
#include <sys/types.h>
#include <termios.h>
#include <time.h>

#include <cstddef>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae::qcs605 {

class Kernel {
 public:
  virtual ~Kernel() = default;

  // File descriptors (device nodes, FIFOs, ptys).
  virtual int open(const char* path, int flags) = 0;  // a descriptor, or -errno
  virtual int close(int fd) = 0;
  virtual long read(int fd, void* buffer, std::size_t bytes) = 0;         // bytes, or -errno
  virtual long write(int fd, const void* buffer, std::size_t bytes) = 0;  // bytes, or -errno
  virtual int ioctl(int fd, unsigned long request, void* argument) = 0;   // >= 0, or -errno
  virtual int poll(pollfd* fds, nfds_t count, int timeout_ms) = 0;        // ready count, or -errno
  // The mapping, or nullptr (the error in `error` as a positive errno value).
  virtual void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset,
                     int& error) = 0;
  virtual int munmap(void* address, std::size_t length) = 0;
  virtual int tcgetattr(int fd, termios& attributes) = 0;
  virtual int tcsetattr(int fd, const termios& attributes) = 0;

  // sysfs, by a path relative to the sysfs root ("bus/iio/devices/iio:device0/name"), so a test
  // can point the root at a temporary folder.
  virtual Status read_sysfs(const std::string& relative_path, std::string& text) = 0;
  virtual Status write_sysfs(const std::string& relative_path, const std::string& text) = 0;
  // Names of the entries of a sysfs folder, sorted (so that discovery does not depend on the
  // order the file system lists them in).
  virtual Status list_sysfs(const std::string& relative_path, std::vector<std::string>& names) = 0;
  virtual std::string sysfs_root() const = 0;

  // Time.
  virtual int clock_gettime(clockid_t clock, timespec& now) = 0;
  // Returns 0 or a positive errno value (EINTR when a signal interrupted the sleep), as the
  // system call does.
  virtual int clock_nanosleep(clockid_t clock, int flags, const timespec& deadline) = 0;

  // Real-time set-up.
  virtual int mlockall(int flags) = 0;
  virtual int sched_setscheduler(pid_t pid, int policy, const sched_param& parameter) = 0;
  virtual int sched_setaffinity(pid_t pid, const cpu_set_t& cpus) = 0;
  virtual int online_cpu_count() = 0;
};

// The real kernel: each call is the system call of the same name.
class LinuxKernel final : public Kernel {
 public:
  explicit LinuxKernel(std::string sysfs_root = "/sys");

  int open(const char* path, int flags) override;
  int close(int fd) override;
  long read(int fd, void* buffer, std::size_t bytes) override;
  long write(int fd, const void* buffer, std::size_t bytes) override;
  int ioctl(int fd, unsigned long request, void* argument) override;
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override;
  void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset,
             int& error) override;
  int munmap(void* address, std::size_t length) override;
  int tcgetattr(int fd, termios& attributes) override;
  int tcsetattr(int fd, const termios& attributes) override;
  Status read_sysfs(const std::string& relative_path, std::string& text) override;
  Status write_sysfs(const std::string& relative_path, const std::string& text) override;
  Status list_sysfs(const std::string& relative_path, std::vector<std::string>& names) override;
  std::string sysfs_root() const override { return sysfs_root_; }
  int clock_gettime(clockid_t clock, timespec& now) override;
  int clock_nanosleep(clockid_t clock, int flags, const timespec& deadline) override;
  int mlockall(int flags) override;
  int sched_setscheduler(pid_t pid, int policy, const sched_param& parameter) override;
  int sched_setaffinity(pid_t pid, const cpu_set_t& cpus) override;
  int online_cpu_count() override;

 private:
  std::string path_of(const std::string& relative_path) const;
  std::string sysfs_root_;
};

// "ENOENT (No such file or directory)" for a positive or negative errno value.
std::string errno_text(int error);

}  // namespace sae::qcs605
