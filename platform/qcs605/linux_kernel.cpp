// The real kernel behind the Kernel seam: each member is the system call of the same name, its
// failure turned into -errno.
#include <dirent.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "platform/qcs605/kernel.hpp"

namespace sae::qcs605 {

namespace {
long result_of(long value) { return value < 0 ? -errno : value; }
}  // namespace

std::string errno_text(int error) {
  if (error < 0) error = -error;
  const char* name = strerrordesc_np(error);
  const char* code = strerrorname_np(error);
  const std::string code_text = code ? std::string(code) : "errno " + std::to_string(error);
  return code_text + " (" + (name ? name : "unknown error") + ")";
}

LinuxKernel::LinuxKernel(std::string sysfs_root) : sysfs_root_(std::move(sysfs_root)) {}

std::string LinuxKernel::path_of(const std::string& relative_path) const {
  return sysfs_root_ + "/" + relative_path;
}

int LinuxKernel::open(const char* path, int flags) {
  return static_cast<int>(result_of(::open(path, flags | O_CLOEXEC)));
}
int LinuxKernel::close(int fd) { return static_cast<int>(result_of(::close(fd))); }
long LinuxKernel::read(int fd, void* buffer, std::size_t bytes) {
  return result_of(::read(fd, buffer, bytes));
}
long LinuxKernel::write(int fd, const void* buffer, std::size_t bytes) {
  return result_of(::write(fd, buffer, bytes));
}
int LinuxKernel::ioctl(int fd, unsigned long request, void* argument) {
  int value;
  // A V4L2 ioctl interrupted by a signal is restarted, as libv4l2's xioctl does.
  do {
    value = ::ioctl(fd, request, argument);
  } while (value < 0 && errno == EINTR);
  return static_cast<int>(result_of(value));
}
int LinuxKernel::poll(pollfd* fds, nfds_t count, int timeout_ms) {
  return static_cast<int>(result_of(::poll(fds, count, timeout_ms)));
}
void* LinuxKernel::mmap(std::size_t length, int protection, int flags, int fd, off_t offset,
                        int& error) {
  void* address = ::mmap(nullptr, length, protection, flags, fd, offset);
  if (address == MAP_FAILED) {
    error = errno;
    return nullptr;
  }
  error = 0;
  return address;
}
int LinuxKernel::munmap(void* address, std::size_t length) {
  return static_cast<int>(result_of(::munmap(address, length)));
}
int LinuxKernel::tcgetattr(int fd, termios& attributes) {
  return static_cast<int>(result_of(::tcgetattr(fd, &attributes)));
}
int LinuxKernel::tcsetattr(int fd, const termios& attributes) {
  return static_cast<int>(result_of(::tcsetattr(fd, TCSANOW, &attributes)));
}

Status LinuxKernel::read_sysfs(const std::string& relative_path, std::string& text) {
  const std::string path = path_of(relative_path);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::error(path + ": cannot open: " + errno_text(errno));
  text.clear();
  char chunk[512];
  for (;;) {
    const ssize_t got = ::read(fd, chunk, sizeof chunk);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const int error = errno;
      ::close(fd);
      return Status::error(path + ": cannot read: " + errno_text(error));
    }
    if (got == 0) break;
    text.append(chunk, static_cast<std::size_t>(got));
  }
  ::close(fd);
  return Status::ok();
}

Status LinuxKernel::write_sysfs(const std::string& relative_path, const std::string& text) {
  const std::string path = path_of(relative_path);
  // O_TRUNC so that a regular file standing in for a sysfs attribute in a test reads back what
  // was written last, as the attribute would.
  const int fd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return Status::error(path + ": cannot open for writing: " + errno_text(errno));
  const ssize_t put = ::write(fd, text.data(), text.size());
  const int error = errno;
  ::close(fd);
  if (put < 0) return Status::error(path + ": cannot write '" + text + "': " + errno_text(error));
  if (static_cast<std::size_t>(put) != text.size())
    return Status::error(path + ": short write of '" + text + "'");
  return Status::ok();
}

Status LinuxKernel::list_sysfs(const std::string& relative_path, std::vector<std::string>& names) {
  const std::string path = path_of(relative_path);
  names.clear();
  DIR* dir = ::opendir(path.c_str());
  if (!dir) return Status::error(path + ": cannot list: " + errno_text(errno));
  while (const dirent* entry = ::readdir(dir)) {
    const std::string name = entry->d_name;
    if (name != "." && name != "..") names.push_back(name);
  }
  ::closedir(dir);
  std::sort(names.begin(), names.end());
  return Status::ok();
}

int LinuxKernel::clock_gettime(clockid_t clock, timespec& now) {
  return static_cast<int>(result_of(::clock_gettime(clock, &now)));
}
int LinuxKernel::clock_nanosleep(clockid_t clock, int flags, const timespec& deadline) {
  return ::clock_nanosleep(clock, flags, &deadline, nullptr);
}
int LinuxKernel::mlockall(int flags) { return static_cast<int>(result_of(::mlockall(flags))); }
int LinuxKernel::sched_setscheduler(pid_t pid, int policy, const sched_param& parameter) {
  return static_cast<int>(result_of(::sched_setscheduler(pid, policy, &parameter)));
}
int LinuxKernel::sched_setaffinity(pid_t pid, const cpu_set_t& cpus) {
  return static_cast<int>(result_of(::sched_setaffinity(pid, sizeof cpus, &cpus)));
}
int LinuxKernel::online_cpu_count() { return static_cast<int>(::sysconf(_SC_NPROCESSORS_ONLN)); }

}  // namespace sae::qcs605
