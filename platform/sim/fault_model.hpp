#pragma once
// The simulator's fault model: which faults each device suffers, when, and how many were injected.
// Every fault is off by default (the default run is the fault-free one). Time windows are in
// simulated seconds; random faults draw from their own stream (SimStream::faults, derived from the
// run seed), one draw per opportunity whether the fault is on or not, so the same seed and
// settings inject the same faults at the same times and the other streams never shift. The
// counters are ground truth for tools and tests (what was injected); the engine never sees them.
#include <cstdint>
#include <string>

#include "hal/clock.hpp"
#include "hal/support/random.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/time_grid.hpp"

namespace sae::sim {

// A closed-open window [start_s, end_s) of simulated time; empty when end_s <= start_s.
struct TimeWindow {
  double start_s = 0.0;
  double end_s = 0.0;
  bool contains(hal::TimeNs t_ns) const {
    const double t = hal::to_seconds(t_ns);
    return t >= start_s && t < end_s;
  }
  bool empty() const { return !(end_s > start_s); }
};

// An axis-aligned box of the world frame (metres); empty when max <= min on either axis.
struct RegionBox {
  double min_x_m = 0.0, min_y_m = 0.0, max_x_m = 0.0, max_y_m = 0.0;
  bool contains(double x_m, double y_m) const {
    return x_m >= min_x_m && x_m < max_x_m && y_m >= min_y_m && y_m < max_y_m;
  }
  bool empty() const { return !(max_x_m > min_x_m && max_y_m > min_y_m); }
};

struct FaultOptions {
  // Depth sensor.
  TimeWindow depth_blackout;                 // frames delivered, all zeros (no return anywhere)
  TimeWindow depth_fault;                    // DepthSensor::read() returns fault
  double depth_dropout_probability = 0.0;    // per frame: the whole frame reads zeros
  TimeWindow depth_max_range;                // frames delivered with every pixel at max range
  double depth_max_range_probability = 0.0;  // per frame: every pixel at max range
  // Wheel encoders.
  TimeWindow odometry_fault;  // BaseDrive::read_odometry() returns fault
  // One wheel's encoder counts wheel_slip_factor x its true travel inside the window or while the
  // base centre is inside the region (a rug): > 1 the wheel spins on the pile, 0 a stalled
  // encoder. The motion itself is unchanged (the model is the encoder's, not the physics').
  TimeWindow wheel_slip;
  RegionBox wheel_slip_region;
  double wheel_slip_factor = 2.0;
  std::int32_t wheel_slip_wheel = 0;  // 0 left, 1 right
  // Stereo camera.
  TimeWindow stereo_fault;               // StereoCamera::read() returns fault (a blackout)
  double stereo_drop_probability = 0.0;  // per due capture: the frame is lost (no_new_data)
  // IMU.
  TimeWindow imu_dropout;              // no IMU samples are produced
  TimeWindow gyro_stuck;               // gyro z repeats the last value from before the window
  double imu_spike_probability = 0.0;  // per sample: gyro z is off by +-imu_spike_rad_s
  double imu_spike_rad_s = 20.0;       // (the sensor's full scale clips it)
  TimeWindow imu_saturation;           // gyro z reads the rail (+-full scale)
  // The robot picked up and set down kidnap_distance_m to its left (else right, ahead, behind:
  // the first free) at kidnap_at_s (< 0: never). The encoders and the gyro do not see it.
  double kidnap_at_s = -1.0;
  double kidnap_distance_m = 0.5;
  // Tick overruns: inside the window, every clock_jump_every_s the clock jumps clock_jump_s past
  // the deadline the engine slept to (the processor was busy elsewhere); the world goes on
  // meanwhile, under the last command.
  TimeWindow clock_jump;
  double clock_jump_every_s = 1.0;
  double clock_jump_s = 0.5;

  Status validate() const;
  // The sim.faults.* keys (windows as NAME.start_s and NAME.end_s).
  void declare_settings(SettingsScope scope);
};

// What was injected, counted by the device models.
struct FaultCounters {
  std::uint64_t depth_blackout_frames = 0;
  std::uint64_t depth_fault_reads = 0;
  std::uint64_t depth_dropout_frames = 0;    // random whole-frame dropouts
  std::uint64_t depth_max_range_frames = 0;  // window and random
  std::uint64_t odometry_fault_reads = 0;
  std::uint64_t wheel_slip_steps = 0;  // physics steps with a slipping wheel that moved
  std::uint64_t stereo_fault_reads = 0;
  std::uint64_t stereo_frames_dropped = 0;
  std::uint64_t imu_samples_dropped = 0;
  std::uint64_t imu_samples_stuck = 0;
  std::uint64_t imu_spikes = 0;
  std::uint64_t imu_samples_saturated = 0;  // every sample at the rail (spikes clipped too)
  std::uint64_t kidnaps = 0;
  std::uint64_t clock_jumps = 0;
};

// The per-opportunity decisions of the random faults, from their own stream.
class FaultModel {
 public:
  void reset(const FaultOptions& options, std::uint64_t stream_seed);
  // One draw each, whether the fault is on or not.
  bool drop_stereo_frame() { return random_.bernoulli(options_.stereo_drop_probability); }
  bool drop_depth_frame() { return random_.bernoulli(options_.depth_dropout_probability); }
  bool max_range_depth_frame() { return random_.bernoulli(options_.depth_max_range_probability); }
  // 0: no spike; else +-1, the spike's sign.
  int imu_spike() {
    const bool spike = random_.bernoulli(options_.imu_spike_probability);
    const bool negative = random_.bernoulli(0.5);
    return spike ? (negative ? -1 : 1) : 0;
  }
  bool wheel_slips(hal::TimeNs t_ns, double x_m, double y_m) const {
    return options_.wheel_slip.contains(t_ns) ||
           (!options_.wheel_slip_region.empty() && options_.wheel_slip_region.contains(x_m, y_m));
  }
  // The time the clock lands on when asked to sleep to deadline_ns from now_ns: the deadline, or
  // past it by clock_jump_s when a jump time of the window falls in (now, deadline].
  hal::TimeNs clock_target(hal::TimeNs now_ns, hal::TimeNs deadline_ns);

  FaultCounters& counters() { return counters_; }
  const FaultCounters& counters() const { return counters_; }

 private:
  FaultOptions options_;
  Random random_;
  FaultCounters counters_;
  TimeGrid jump_times_;  // every clock_jump_every_s from the window's start
  hal::TimeNs jump_end_ns_ = 0;
  hal::TimeNs jump_ns_ = 0;
};

// One fault key without its "sim.faults." prefix, through a registry over declare_settings (the
// tools declare the keys into the run's registry instead; this serves a caller with fault options
// alone). Errors name `where` and the key.
Status apply_fault_setting(const std::string& key, const std::string& value, FaultOptions& options,
                           const std::string& where);
// Every fault key with its current value, one per line, each prefixed "sim.faults.".
std::string fault_setting_keys(const FaultOptions& options);

}  // namespace sae::sim
