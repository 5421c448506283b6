// The simulated IMU: its HAL face (SimImu, a queue of samples) and its model, the true turn rate
// and acceleration with bias walk, noise, scale error and the IMU faults (SimBackend::sample_imu).
#include <algorithm>
#include <cmath>

#include "platform/sim/sim_backend.hpp"

namespace sae::sim {

namespace {
constexpr double kGravity_m_s2 = 9.80665;
}  // namespace

namespace detail {

hal::ImuInfo SimImu::info() const {
  hal::ImuInfo info;
  info.sample_rate_hz = backend_.options_.imu.sample_rate_hz;
  info.gyro_full_scale_rad_s = backend_.options_.imu.gyro_full_scale_rad_s;
  return info;
}
std::size_t SimImu::read(hal::ImuSample* out, std::size_t capacity) {
  SimBackend& b = backend_;
  const std::size_t n = std::min(capacity, b.imu_count_);
  const std::size_t size = b.imu_queue_.size();
  for (std::size_t i = 0; i < n; ++i) out[i] = b.imu_queue_[(b.imu_head_ + i) % size];
  if (size > 0) b.imu_head_ = (b.imu_head_ + n) % size;
  b.imu_count_ -= n;
  return n;
}

}  // namespace detail

void SimBackend::sample_imu(hal::TimeNs t_ns) {
  const double dt_s = static_cast<double>(t_ns - imu_last_ns_) * 1e-9;
  if (dt_s <= 0.0) return;
  const double drift = options_.drift_scale;
  const GyroNoiseOptions& g = options_.gyro;
  const double rate_hz = 1.0 / dt_s;
  // Average true rate over the sample interval, so integrating perfect gyro samples gives the
  // true heading exactly.
  const double true_rate = (yaw_unwrapped_rad_ - imu_last_yaw_rad_) / dt_s;
  const double true_accel = (linear_m_s_ - imu_last_linear_m_s_) / dt_s;
  imu_last_yaw_rad_ = yaw_unwrapped_rad_;
  imu_last_linear_m_s_ = linear_m_s_;
  imu_last_ns_ = t_ns;
  gyro_bias_rad_s_ +=
      gyro_random_.normal() * g.bias_random_walk_rad_s_per_sqrt_s * drift * std::sqrt(dt_s);
  const double white = g.white_noise_rad_s_per_sqrt_hz * drift * std::sqrt(rate_hz);
  const double n0 = gyro_random_.normal(), n1 = gyro_random_.normal(), n2 = gyro_random_.normal();
  const double a0 = accel_random_.normal(), a1 = accel_random_.normal(),
               a2 = accel_random_.normal();
  const int spike = faults_.imu_spike();
  if (options_.faults.imu_dropout.contains(t_ns)) {
    ++faults_.counters().imu_samples_dropped;
    return;
  }

  hal::ImuSample sample;
  sample.stamp_ns = t_ns;
  sample.gyro_rad_s[0] = white * n0;
  sample.gyro_rad_s[1] = white * n1;
  double gyro_z = true_rate * (drift == 0.0 ? 1.0 : gyro_scale_) + gyro_bias_rad_s_ + white * n2;
  if (options_.faults.gyro_stuck.contains(t_ns)) {
    gyro_z = last_gyro_z_;
    ++faults_.counters().imu_samples_stuck;
  }
  if (spike != 0) {
    gyro_z += spike * options_.faults.imu_spike_rad_s;
    ++faults_.counters().imu_spikes;
  }
  const double rail = options_.imu.gyro_full_scale_rad_s;
  if (options_.faults.imu_saturation.contains(t_ns)) gyro_z = gyro_z < 0.0 ? -rail : rail;
  if (std::abs(gyro_z) >= rail) {
    gyro_z = gyro_z < 0.0 ? -rail : rail;
    ++faults_.counters().imu_samples_saturated;
  }
  last_gyro_z_ = gyro_z;
  sample.gyro_rad_s[2] = gyro_z;
  const double sigma_a = options_.accel.white_noise_m_s2;
  sample.accel_m_s2[0] = true_accel + sigma_a * a0;
  sample.accel_m_s2[1] = linear_m_s_ * angular_rad_s_ + sigma_a * a1;
  sample.accel_m_s2[2] = kGravity_m_s2 + sigma_a * a2;

  const std::size_t size = imu_queue_.size();
  if (imu_count_ == size) {
    imu_head_ = (imu_head_ + 1) % size;  // drop the oldest
    --imu_count_;
    ++imu_overflow_;
  }
  imu_queue_[(imu_head_ + imu_count_) % size] = sample;
  ++imu_count_;
}

}  // namespace sae::sim
