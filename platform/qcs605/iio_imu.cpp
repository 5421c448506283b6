#include "platform/qcs605/iio_imu.hpp"

#include <fcntl.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/support/number_text.hpp"

namespace sae::qcs605 {

namespace {

std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\t'))
    text.pop_back();
  std::size_t start = 0;
  while (start < text.size() && (text[start] == ' ' || text[start] == '\t')) ++start;
  return text.substr(start);
}

bool ends_with(const std::string& text, const std::string& tail) {
  return text.size() >= tail.size() &&
         text.compare(text.size() - tail.size(), tail.size(), tail) == 0;
}

Matrix3 multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) m[3 * r + c] += a[3 * r + k] * b[3 * k + c];
  return m;
}

constexpr const char* kChannelNames[] = {"anglvel_x", "anglvel_y", "anglvel_z", "accel_x",
                                         "accel_y",   "accel_z",   "timestamp"};

}  // namespace

Status parse_iio_mount_matrix(const std::string& text, Matrix3& matrix) {
  const std::string t = trimmed(text);
  // Three rows split by ';', three numbers each split by ',', blanks around each allowed; the
  // numbers through the project's one parser (sscanf's %lf reads the C locale's decimal point).
  double v[9];
  std::size_t count = 0, start = 0;
  for (int row = 0; row < 3; ++row) {
    const std::size_t row_end = row < 2 ? t.find(';', start) : t.size();
    if (row_end == std::string::npos) break;
    std::size_t cell = start;
    for (int column = 0; column < 3; ++column) {
      const std::size_t end = column < 2 ? t.find(',', cell) : row_end;
      if (end == std::string::npos || end > row_end) break;
      if (!parse_real(trimmed(t.substr(cell, end - cell)), v[count])) break;
      ++count;
      cell = end + 1;
    }
    start = row_end + 1;
  }
  if (count != 9)
    return Status::error("mount matrix '" + t + "' is not 'a, b, c; d, e, f; g, h, i'");
  for (int i = 0; i < 9; ++i) matrix[static_cast<std::size_t>(i)] = v[i];
  return Status::ok();
}

Status IioImuOptions::validate() const {
  ValidationReport r("iio imu");
  r.require(!device_name.empty(), "imu.name is empty (the IIO device's name attribute)");
  r.require_range("imu.sample_rate_hz", sample_rate_hz, 1.0, 10000.0, "Hz");
  r.require_range("imu.kernel_buffer_samples", static_cast<double>(kernel_buffer_samples), 2, 65536,
                  "samples");
  r.require_range("imu.queue_capacity", static_cast<double>(queue_capacity), 1, 65536, "samples");
  for (const double m : mount) r.require(std::isfinite(m), "imu.mount_matrix is not finite");
  return r.status();
}

IioImu::~IioImu() { close(); }

Status IioImu::fail(const std::string& what) {
  close();
  return Status::error(
      "IIO device '" + options_.device_name + "'" +
      (device_folder_.empty() ? "" : " (" + kernel_.sysfs_root() + "/" + device_folder_ + ")") +
      ": " + what);
}

Status IioImu::find_device() {
  std::vector<std::string> entries;
  Status s = kernel_.list_sysfs("bus/iio/devices", entries);
  if (!s) return s;
  std::string seen;
  for (const std::string& entry : entries) {
    if (entry.rfind("iio:device", 0) != 0) continue;
    std::string name;
    if (!kernel_.read_sysfs("bus/iio/devices/" + entry + "/name", name)) continue;
    name = trimmed(name);
    seen += (seen.empty() ? "" : ", ") + entry + " '" + name + "'";
    if (name == options_.device_name) {
      device_folder_ = "bus/iio/devices/" + entry;
      node_ = options_.dev_dir + "/" + entry;
      return Status::ok();
    }
  }
  return Status::error("no IIO device named '" + options_.device_name + "' under " +
                       kernel_.sysfs_root() +
                       "/bus/iio/devices (found: " + (seen.empty() ? "none" : seen) + ")");
}

Status IioImu::read_attribute(const std::string& name, std::string& text) {
  return kernel_.read_sysfs(device_folder_ + "/" + name, text);
}

Status IioImu::read_number(const std::string& name, double& value) {
  std::string text;
  Status s = read_attribute(name, text);
  if (!s) return s;
  text = trimmed(text);
  if (!parse_real(text, value)) return Status::error(name + " holds '" + text + "', not a number");
  return Status::ok();
}

Status IioImu::open(const IioImuOptions& options) {
  close();
  options_ = options;
  device_folder_.clear();
  Status s = options.validate();
  if (!s) return s;
  s = find_device();
  if (!s) return s;
  // A buffer left enabled by an earlier run locks the scan elements.
  s = kernel_.write_sysfs(device_folder_ + "/buffer/enable", "0");
  if (!s) return fail(s.message());

  // Enable exactly the channels the HAL needs, so the scan holds nothing else.
  std::vector<std::string> elements;
  s = kernel_.list_sysfs(device_folder_ + "/scan_elements", elements);
  if (!s) return fail(s.message());
  bool found[kChannels] = {};
  for (const std::string& element : elements) {
    if (!ends_with(element, "_en") || element.rfind("in_", 0) != 0) continue;
    const std::string channel = element.substr(3, element.size() - 6);
    int wanted = -1;
    for (int c = 0; c < kChannels; ++c)
      if (channel == kChannelNames[c]) wanted = c;
    s = kernel_.write_sysfs(device_folder_ + "/scan_elements/" + element, wanted >= 0 ? "1" : "0");
    if (!s) return fail(s.message());
    if (wanted < 0) continue;
    found[wanted] = true;
    IioScanChannel& c = channels_[static_cast<std::size_t>(wanted)];
    c.name = channel;
    std::string text;
    s = read_attribute("scan_elements/in_" + channel + "_type", text);
    if (s) s = parse_iio_type(text, c.type);
    if (!s) return fail(s.message());
    s = read_attribute("scan_elements/in_" + channel + "_index", text);
    if (!s) return fail(s.message());
    text = trimmed(text);
    std::int64_t index = -1;
    const bool is_index = parse_integer(text, index, 0, 1023);
    c.index = static_cast<int>(index);
    if (!is_index)
      return fail("scan_elements/in_" + channel + "_index holds '" + text + "', not an index");
  }
  std::string missing;
  for (int c = 0; c < kChannels; ++c)
    if (!found[c]) missing += (missing.empty() ? "in_" : ", in_") + std::string(kChannelNames[c]);
  if (!missing.empty()) return fail("scan elements missing: " + missing);
  if (channels_[timestamp].type.storage_bits != 64 || !channels_[timestamp].type.is_signed)
    return fail("in_timestamp is not a signed 64-bit element");
  std::vector<IioScanChannel> all(channels_.begin(), channels_.end());
  scan_bytes_ = layout_iio_scan(all);
  for (const IioScanChannel& placed : all)
    for (IioScanChannel& c : channels_)
      if (c.name == placed.name) c.offset_bytes = placed.offset_bytes;

  // The kernel stamps with CLOCK_REALTIME unless told otherwise; the engine's clock is
  // CLOCK_MONOTONIC, and the clock may only be changed while the buffer is disabled.
  s = kernel_.write_sysfs(device_folder_ + "/current_timestamp_clock", "monotonic\n");
  if (!s) return fail("cannot set the timestamp clock to monotonic: " + s.message());
  std::string clock_text;
  s = read_attribute("current_timestamp_clock", clock_text);
  if (!s || trimmed(clock_text) != "monotonic")
    return fail("current_timestamp_clock reads '" + trimmed(clock_text) + "', not 'monotonic'");

  // Scales: one per channel type (in_anglvel_scale), or per axis (in_anglvel_x_scale) on some
  // drivers, in which case the x axis's is taken and the others must match.
  const auto type_scale = [&](const char* type, double& scale, double& offset) -> Status {
    const std::string base = std::string("in_") + type;
    Status r = read_number(base + "_scale", scale);
    if (!r) {
      r = read_number(base + "_x_scale", scale);
      if (!r) return Status::error("no " + base + "_scale (nor " + base + "_x_scale)");
      for (const char* axis : {"_y_scale", "_z_scale"}) {
        double other = 0.0;
        if (read_number(base + axis, other) && other != scale)
          return Status::error(base + axis + " differs from " + base + "_x_scale");
      }
    }
    if (!(scale > 0.0)) return Status::error(base + "_scale is not positive");
    offset = 0.0;
    if (!read_number(base + "_offset", offset)) offset = 0.0;
    return Status::ok();
  };
  s = type_scale("anglvel", gyro_scale_, gyro_offset_);
  if (s) s = type_scale("accel", accel_scale_, accel_offset_);
  if (!s) return fail(s.message());
  const auto kernel_matrix = [&](const char* type, Matrix3& matrix) -> Status {
    std::string text;
    if (!read_attribute(std::string("in_") + type + "_mount_matrix", text) &&
        !read_attribute("mount_matrix", text)) {
      matrix = options_.mount;  // the driver declares none: the chip frame is the device frame
      return Status::ok();
    }
    Matrix3 m{};
    Status r = parse_iio_mount_matrix(text, m);
    if (!r) return Status::error(std::string("in_") + type + "_mount_matrix: " + r.message());
    matrix = multiply(options_.mount, m);
    return Status::ok();
  };
  s = kernel_matrix("anglvel", gyro_matrix_);
  if (s) s = kernel_matrix("accel", accel_matrix_);
  if (!s) return fail(s.message());

  double rate = 0.0;
  if (read_number("sampling_frequency", rate)) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", options.sample_rate_hz);
    s = kernel_.write_sysfs(device_folder_ + "/sampling_frequency", text);
    if (!s) return fail(s.message());
  }
  s = kernel_.write_sysfs(device_folder_ + "/buffer/length",
                          std::to_string(options.kernel_buffer_samples));
  if (!s) return fail(s.message());

  pending_.assign(scan_bytes_ * 64, 0);
  pending_bytes_ = 0;
  queue_.assign(options.queue_capacity, hal::ImuSample{});
  queue_head_ = queue_size_ = 0;
  have_stamp_ = false;

  fd_ = kernel_.open(node_.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd_ < 0) {
    const int error = fd_;
    fd_ = -1;
    return fail(node_ + ": cannot open: " + errno_text(error));
  }
  s = kernel_.write_sysfs(device_folder_ + "/buffer/enable", "1");
  if (!s) return fail(s.message());
  enabled_ = true;
  return Status::ok();
}

void IioImu::close() {
  if (enabled_) kernel_.write_sysfs(device_folder_ + "/buffer/enable", "0");
  enabled_ = false;
  if (fd_ >= 0) kernel_.close(fd_);
  fd_ = -1;
}

void IioImu::decode(const std::uint8_t* scan) {
  const auto value = [&](int axis) {
    const IioScanChannel& c = channels_[static_cast<std::size_t>(axis)];
    return static_cast<double>(decode_iio_element(scan + c.offset_bytes, c.type));
  };
  hal::ImuSample sample;
  sample.stamp_ns = static_cast<hal::TimeNs>(
      decode_iio_element(scan + channels_[timestamp].offset_bytes, channels_[timestamp].type));
  ++counters_.samples;
  if (have_stamp_ && sample.stamp_ns <= last_stamp_ns_) {
    ++counters_.rejected_stamp;
    return;
  }
  last_stamp_ns_ = sample.stamp_ns;
  have_stamp_ = true;
  double gyro[3], accel[3];
  for (int i = 0; i < 3; ++i) {
    gyro[i] = (value(gyro_x + i) + gyro_offset_) * gyro_scale_;
    accel[i] = (value(accel_x + i) + accel_offset_) * accel_scale_;
  }
  for (int r = 0; r < 3; ++r) {
    sample.gyro_rad_s[r] = 0.0;
    sample.accel_m_s2[r] = 0.0;
    for (int k = 0; k < 3; ++k) {
      sample.gyro_rad_s[r] += gyro_matrix_[static_cast<std::size_t>(3 * r + k)] * gyro[k];
      sample.accel_m_s2[r] += accel_matrix_[static_cast<std::size_t>(3 * r + k)] * accel[k];
    }
  }
  if (queue_size_ == queue_.size()) {
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_size_;
    ++counters_.dropped_overflow;
  }
  queue_[(queue_head_ + queue_size_) % queue_.size()] = sample;
  ++queue_size_;
}

void IioImu::drain() {
  if (fd_ < 0) return;
  for (;;) {
    const long got =
        kernel_.read(fd_, pending_.data() + pending_bytes_, pending_.size() - pending_bytes_);
    if (got == -EAGAIN || got == 0) return;
    if (got < 0) {
      ++counters_.read_errors;
      return;
    }
    pending_bytes_ += static_cast<std::size_t>(got);
    std::size_t used = 0;
    while (pending_bytes_ - used >= scan_bytes_) {
      decode(pending_.data() + used);
      used += scan_bytes_;
    }
    // A read may end inside a scan (a FIFO, or a partial read): the tail waits for the rest.
    std::memmove(pending_.data(), pending_.data() + used, pending_bytes_ - used);
    pending_bytes_ -= used;
  }
}

std::size_t IioImu::read(hal::ImuSample* out, std::size_t capacity) {
  drain();
  std::size_t n = 0;
  while (n < capacity && queue_size_ > 0) {
    out[n++] = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_size_;
  }
  return n;
}

}  // namespace sae::qcs605
