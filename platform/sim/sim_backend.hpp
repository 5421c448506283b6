#pragma once
// Desktop-simulation backend: implements every hal/ interface over a ground-truth World.
// Time is simulated: Clock::sleep_until_ns(t) advances physics and sensors to t (physics steps on
// a fixed grid of 1/physics_rate_hz; IMU samples and depth frames on their own grids). All storage
// is reserved in init(); the hal read/command/sleep paths never allocate. Ground truth (true pose,
// collisions, ...) is offered only through SimBackend's own accessors, never through the Hal.
//
// Physics: round footprint on a differential drive; velocity and acceleration limits; exact
// constant-velocity arcs per physics step. A step whose translation would put the footprint into
// an obstacle keeps its rotation (a centred round robot can always turn in place), stops the
// translation at the contact (bisection, 12 rounds) and zeroes the linear velocity; entering
// contact counts one collision.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hal/hal.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/random.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/fault_model.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "platform/sim/time_grid.hpp"
#include "platform/sim/world.hpp"

namespace sae::sim {

struct RobotOptions {
  double footprint_radius_m = 0.17;
  double wheel_base_m = 0.23;
  // The bumper stays pressed while the footprint is within this distance of an obstacle after a
  // blocked move.
  double contact_margin_m = 0.01;
};

struct DriveLimitOptions {
  double max_linear_m_s = 0.3;
  double max_angular_rad_s = 1.0;
  double max_linear_accel_m_s2 = 0.5;
  double max_angular_accel_rad_s2 = 2.0;
};

// Wheel-encoder error model. Defaults at drift_scale 1 (1-sigma):
//  distance error ~1.0 % of distance travelled (per-run scale 1 %, per-wheel 0.2 %, slip
//  5 mm/sqrt(m)); encoder-only heading error ~0.014 rad per radian turned (wheel scale and track
//  width, 1 % each), and over d metres
//  straight sqrt((0.012 d)^2 + 0.031^2 d) rad from the wheel difference and slip.
//  (test_sim_physics bounds both over 40 seeds.)
struct OdometryNoiseOptions {
  double scale_error_sigma = 0.01;         // per-run common wheel-radius error (fraction)
  double wheel_scale_error_sigma = 0.002;  // per-run independent error of each wheel (fraction)
  double slip_sigma_m_per_sqrt_m = 0.005;  // white slip on each increment: sigma*sqrt(|increment|)
  // Per-run error of the effective track width (the wheels' contact points are not where the
  // nominal wheel base says): scales the encoders' turn, not their distance.
  double track_width_error_sigma = 0.01;  // fraction of robot.wheel_base_m
};

// Gyro (z axis) error model. Defaults at drift_scale 1: heading drift ~2-3 deg per minute (1-sigma)
// from a constant bias (sigma 0.0005 rad/s = 1.7 deg/min), a bias random walk and white noise.
struct GyroNoiseOptions {
  double white_noise_rad_s_per_sqrt_hz = 0.0005;  // noise density (angle random walk rad/sqrt(s))
  double initial_bias_sigma_rad_s = 0.0005;
  double bias_random_walk_rad_s_per_sqrt_s = 0.0001;
  double scale_error_sigma = 0.002;  // per-run fraction
};

struct AccelNoiseOptions {
  double white_noise_m_s2 = 0.02;  // per-sample sigma, each axis (not scaled by drift_scale)
};

struct DepthSimOptions {
  int width_px = 160;
  int height_px = 8;  // rows replicate the planar geometry; each pixel has its own noise
  double horizontal_fov_rad = 60.0 * kPi / 180.0;
  double min_range_m = 0.2;
  double max_range_m = 4.0;
  double noise_sigma_base_m = 0.005;  // sigma(z) = base + quadratic * z^2 (z = depth)
  double noise_sigma_quadratic_per_m = 0.01;
  double grazing_dropout_angle_rad = 75.0 * kPi / 180.0;  // from the surface normal
  double random_dropout_probability = 0.005;
  double frame_rate_hz = 10.0;
  Pose2 mount;  // optical centre in the base frame; default base centre facing forward
};

struct ImuSimOptions {
  double sample_rate_hz = 100.0;
  std::size_t queue_capacity = 64;  // samples; overflow drops the oldest and is counted
  // Gyro full scale (500 deg/s, a common MEMS range): readings are clipped to +-this and the
  // value is in ImuInfo, so a reader can tell a reading at the rail.
  double gyro_full_scale_rad_s = 500.0 * kPi / 180.0;
};

struct StereoSimOptions {
  bool enabled = true;  // false: read() never delivers a frame (info() stays complete)
  int width_px = 320;
  int height_px = 240;
  double horizontal_fov_rad = 70.0 * kPi / 180.0;
  double baseline_m = 0.06;
  double frame_rate_hz = 10.0;
  Pose2 mount;
  // Auto-exposure: the relative exposure follows a seeded random walk (sigma per frame) kept in
  // [min, max], so images change brightness like a real camera's.
  double exposure_step_sigma = 0.02;
  double exposure_min = 0.75;
  double exposure_max = 1.25;
  StereoRendererOptions renderer;
};

struct SimOptions {
  RobotOptions robot;
  DriveLimitOptions limits;
  OdometryNoiseOptions odometry;
  GyroNoiseOptions gyro;
  AccelNoiseOptions accel;
  // Multiplies every odometry and gyro noise and bias: 0 = perfect odometry, 1 = default.
  double drift_scale = 1.0;
  DepthSimOptions depth;
  ImuSimOptions imu;
  StereoSimOptions stereo;
  double physics_rate_hz = 200.0;
  FaultOptions faults;
  Status validate() const;
};

// Random stream ids (derive_seed(run_seed, id)).
enum class SimStream : std::uint64_t {
  encoder_calibration = 1,
  encoder_slip = 2,
  gyro = 3,
  accel = 4,
  depth = 5,
  stereo = 6,
  exposure = 7,
  faults = 8,
};

class SimBackend;

// The camera model StereoSimOptions describe (pixel centres at integer coordinates).
hal::StereoCameraInfo stereo_camera_info(const StereoSimOptions& stereo);

namespace detail {
// What every simulated device holds: the backend whose state it reads and drives (each device is
// a friend of the backend).
class SimDevice {
 public:
  explicit SimDevice(SimBackend& backend) : backend_(backend) {}

 protected:
  SimBackend& backend_;
};
class SimClock final : public hal::Clock, SimDevice {
 public:
  using SimDevice::SimDevice;
  hal::TimeNs now_ns() const override;
  void sleep_until_ns(hal::TimeNs deadline_ns) override;
};
class SimDepth final : public hal::DepthSensor, SimDevice {
 public:
  using SimDevice::SimDevice;
  hal::DepthSensorInfo info() const override;
  hal::ReadResult read(hal::DepthFrame& frame) override;
};
class SimImu final : public hal::Imu, SimDevice {
 public:
  using SimDevice::SimDevice;
  hal::ImuInfo info() const override;
  std::size_t read(hal::ImuSample* out, std::size_t capacity) override;
};
class SimDrive final : public hal::BaseDrive, SimDevice {
 public:
  using SimDevice::SimDevice;
  hal::BaseLimits limits() const override;
  void command(const hal::VelocityCommand& command) override;
  hal::ReadResult read_odometry(hal::WheelOdometry& odometry) override;
  hal::BumperState bumper() const override;
};
// A camera that captures at frame_rate_hz: read() delivers a new pair when a capture time has
// passed since the last read (rendered then, at the current truth pose, so an engine that reads
// only on keyframes pays only for those), else no_new_data; fault inside
// FaultOptions::stereo_fault.
class SimStereo final : public hal::StereoCamera, SimDevice {
 public:
  using SimDevice::SimDevice;
  hal::StereoCameraInfo info() const override;
  hal::ReadResult read(hal::StereoFrame& frame) override;
};
}  // namespace detail

class SimBackend {
 public:
  SimBackend();
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  // Copies the world (computing its clearance), validates options and reserves all storage.
  // The robot starts at world.start at time 0.
  Status init(const World& world, const SimOptions& options, std::uint64_t seed);
  // References to this backend's devices; valid while the backend lives.
  hal::Hal hal();

  // Advances physics and sensors to t (what Clock::sleep_until_ns does). Never goes backwards.
  void advance_to(hal::TimeNs t_ns);
  hal::TimeNs now_ns() const { return now_ns_; }

  // Ground truth, for scoring by tools/tests only:
  Pose2 true_pose() const { return pose_; }  // world frame
  // Kidnaps the robot: puts the base at `pose` (world frame) at rest. The encoders and the gyro
  // do not see the move, as with a robot picked up and set down; used by evaluation tools
  // (relocalisation from fixed poses), never by the engine. Refused where the footprint is not
  // free.
  Status teleport(const Pose2& pose);
  Pose2 true_start_pose() const { return world_.start; }
  std::uint64_t collisions() const { return collisions_; }
  double distance_travelled_m() const { return distance_travelled_m_; }
  const World& world() const { return world_; }
  double true_yaw_rate_rad_s() const { return angular_rad_s_; }
  double true_speed_m_s() const { return linear_m_s_; }
  // True from a blocked move until the footprint is contact_margin_m clear of every obstacle
  // (collisions() counts the false -> true transitions).
  bool in_contact() const { return in_contact_; }
  // In contact with the touching obstacle in the front half (what hal BaseDrive::bumper() reports).
  bool bumper_pressed() const;
  const SimOptions& options() const { return options_; }
  std::uint64_t imu_overflow_count() const { return imu_overflow_; }
  // What the fault model injected so far (fault_model.hpp).
  const FaultCounters& fault_counters() const { return faults_.counters(); }
  std::uint64_t depth_frames_rendered() const { return depth_sequence_; }
  std::uint32_t stereo_frames_rendered() const { return stereo_renderer_.frames_rendered(); }
  const StereoRenderer& stereo_renderer() const { return stereo_renderer_; }
  // Per-run calibration errors actually drawn (for tests of the noise model).
  double left_wheel_scale() const { return left_scale_; }
  double right_wheel_scale() const { return right_scale_; }
  // True effective track width over the nominal robot.wheel_base_m.
  double track_width_scale() const { return track_width_scale_; }
  double gyro_scale() const { return gyro_scale_; }
  double gyro_bias_rad_s() const { return gyro_bias_rad_s_; }

  // Renders one planar depth scan (no noise) from a world-frame pose into ranges_m (width_px
  // entries of depth z, 0 beyond range or grazing). For tests; allocation-free; does nothing
  // before a successful init().
  void render_noiseless(const Pose2& sensor_pose, float* depth_z_m) const;

  static std::size_t bytes_required(const SimOptions& options, const World& world);

 private:
  friend class detail::SimClock;
  friend class detail::SimDepth;
  friend class detail::SimImu;
  friend class detail::SimDrive;
  friend class detail::SimStereo;

  // A read at a time inside the device's fault window fails: counted in `fault_reads`, true.
  bool read_fails(const TimeWindow& window, std::uint64_t& fault_reads);
  // read_fails, and a read before init() fails as well (the depth and odometry reads; the stereo
  // camera delivers nothing then instead).
  bool read_refused(const TimeWindow& window, std::uint64_t& fault_reads);
  void physics_step(double dt_s, hal::TimeNs step_ns);
  // The kidnap fault: the base set down kidnap_distance_m aside (fault_model.hpp).
  void kidnap();
  bool footprint_free(const Pose2& pose) const;
  void sample_imu(hal::TimeNs t_ns);
  void render_depth(hal::TimeNs t_ns);
  // Casts one ray; returns range (metres along the ray) and the incidence angle from the normal,
  // or range < 0 when nothing is hit within max_range.
  double cast_ray(const Point2& from, double angle_rad, double max_range_m,
                  double& incidence_rad) const;

  World world_;
  SimOptions options_;
  bool initialised_ = false;

  detail::SimClock clock_;
  detail::SimDepth depth_;
  detail::SimImu imu_;
  detail::SimDrive drive_;
  detail::SimStereo stereo_;

  Random encoder_random_;
  Random gyro_random_;
  Random accel_random_;
  Random depth_random_;
  FaultModel faults_;
  bool kidnapped_ = false;

  hal::TimeNs now_ns_ = 0;
  TimeGrid physics_times_;
  TimeGrid imu_times_;
  TimeGrid depth_times_;

  // Truth state.
  Pose2 pose_;
  double yaw_unwrapped_rad_ = 0.0;
  double linear_m_s_ = 0.0;
  double angular_rad_s_ = 0.0;
  hal::VelocityCommand target_;
  bool in_contact_ = false;
  std::uint64_t collisions_ = 0;
  double distance_travelled_m_ = 0.0;

  // Encoders.
  double left_scale_ = 1.0;
  double right_scale_ = 1.0;
  double track_width_scale_ = 1.0;
  double left_wheel_m_ = 0.0;
  double right_wheel_m_ = 0.0;
  hal::TimeNs odometry_stamp_ns_ = 0;
  hal::TimeNs odometry_read_stamp_ns_ = -1;

  // IMU.
  double gyro_bias_rad_s_ = 0.0;
  double gyro_scale_ = 1.0;
  double last_gyro_z_ = 0.0;
  double imu_last_yaw_rad_ = 0.0;
  double imu_last_linear_m_s_ = 0.0;
  hal::TimeNs imu_last_ns_ = 0;
  std::vector<hal::ImuSample> imu_queue_;  // ring buffer, capacity fixed at init
  std::size_t imu_head_ = 0;
  std::size_t imu_count_ = 0;
  std::uint64_t imu_overflow_ = 0;

  // Depth.
  hal::DepthSensorInfo depth_info_;
  std::vector<float> depth_frame_;   // newest rendered frame
  std::vector<float> depth_planar_;  // one noiseless row
  std::vector<double> depth_incidence_;
  std::vector<double> depth_ray_angle_;  // per column, relative to the optical axis
  hal::TimeNs depth_stamp_ns_ = 0;
  std::uint32_t depth_sequence_ = 0;
  std::uint32_t depth_read_sequence_ = 0;
  hal::StereoCameraInfo stereo_info_;
  StereoRenderer stereo_renderer_;
  Random exposure_random_;
  double exposure_ = 1.0;
  TimeGrid stereo_times_;
};

}  // namespace sae::sim
