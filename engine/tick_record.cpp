// The tick-end record and its sub-hashes (tick_record.hpp). Kept apart from engine.cpp so the tick
// itself carries only the one call that fills it.
#include "engine/engine.hpp"

namespace sae::engine {

namespace {

void add_pose(OutputHash& hash, const Pose2& pose) {
  hash.add_double(pose.x);
  hash.add_double(pose.y);
  hash.add_double(pose.yaw);
}

}  // namespace

void Engine::record_tick_end(hal::TimeNs now_ns, hal::VelocityCommand command) {
  // Perception: the live estimate and everything read from the devices this tick.
  add_pose(perception_hash_, pose_map_);
  add_pose(perception_hash_, dead_reckoning_.pose());
  perception_hash_.add_double(dead_reckoning_.distance_m());
  perception_hash_.add_u64(keyframes_.size());
  perception_hash_.add_u64(dead_reckoning_.bias_updates());
  perception_hash_.add_u64(counters_.imu_samples);
  perception_hash_.add_u64(counters_.depth_faults ^ (counters_.odometry_faults << 16) ^
                           (counters_.gyro_faults << 32) ^ (counters_.encoder_faults << 48));
  if (counters_.depth_frames != hashed_depth_frames_) {
    hashed_depth_frames_ = counters_.depth_frames;
    perception_hash_.add_u64(counters_.depth_frames);
    perception_hash_.add_floats(ranges_.data(), ranges_.size());
  }

  // Grid: the cells the planners saw, folded once per snapshot (only the changed box is copied).
  if (snapshot_.sequence != hashed_snapshot_sequence_) {
    hashed_snapshot_sequence_ = snapshot_.sequence;
    grid_hash_.add_u64(snapshot_.sequence);
    grid_hash_.add_cells(snapshot_.grid, snapshot_.changed);
  }

  // SLAM: the graph's size, its corrections and the back-end's progress.
  slam_hash_.add_u64(slam_.graph().node_count());
  slam_hash_.add_u64(slam_.graph().edge_count());
  slam_hash_.add_u64(slam_.loop_closures());
  slam_hash_.add_u64(slam_.optimisations() ^ (slam_.rebuilds() << 32));
  slam_hash_.add_u64(slam_.refused_edges() ^ (slam_.failed_optimisations() << 32) ^
                     (slam_.busy() ? 1ull << 63 : 0));
  add_pose(slam_hash_, slam_.map_from_odometry());

  // Mission: its state, the uncertainty reference and every plan it sent.
  mission_hash_.add_u64(static_cast<std::uint64_t>(mission_.state()));
  mission_hash_.add_u64(uncertainty_reference_id_);
  if (counters_.plans_sent != hashed_plans_sent_) {
    hashed_plans_sent_ = counters_.plans_sent;
    const algos::Plan& plan = motion_.plan();
    mission_hash_.add_u64(counters_.plans_sent);
    mission_hash_.add_u64(static_cast<std::uint64_t>(plan.kind) ^
                          (static_cast<std::uint64_t>(plan.plan_id) << 8) ^
                          (static_cast<std::uint64_t>(plan.planner_id) << 40));
    for (const Point2& p : plan.path) {
      mission_hash_.add_double(p.x);
      mission_hash_.add_double(p.y);
    }
    mission_hash_.add_double(plan.final_yaw_rad ? *plan.final_yaw_rad : -1e300);
    mission_hash_.add_double(plan.rotation_rad);
    mission_hash_.add_double(plan.timeout_s);
  }

  // Motion: what the local planner reports and the command it led to.
  const algos::MotionStatus& motion = motion_.status();
  motion_hash_.add_u64(static_cast<std::uint64_t>(motion.outcome) ^
                       (static_cast<std::uint64_t>(motion.failure) << 8) ^
                       (static_cast<std::uint64_t>(motion.mode) << 16) ^
                       (static_cast<std::uint64_t>(motion.kind) << 24) ^
                       (static_cast<std::uint64_t>(motion.plan_id) << 32));
  motion_hash_.add_double(motion.remaining_m);
  motion_hash_.add_double(motion.yaw_error_rad);
  motion_hash_.add_double(motion.accumulated_rotation_rad);
  motion_hash_.add_u64(static_cast<std::uint64_t>(motion.blocked_ticks) ^
                       (static_cast<std::uint64_t>(motion.recovery_stage) << 32) ^
                       (zero_velocity_holding_ ? 1ull << 63 : 0));
  motion_hash_.add_u64(motion.emergency_stops ^ (motion.plans_ended << 32));
  motion_hash_.add_double(command.linear_m_s);
  motion_hash_.add_double(command.angular_rad_s);

  tick_end_.tick += 1;
  tick_end_.now_ns = now_ns;
  tick_end_.engine_state = static_cast<std::uint8_t>(state_);
  tick_end_.mission_state = static_cast<std::uint8_t>(mission_.state());
  tick_end_.linear_m_s = command.linear_m_s;
  tick_end_.angular_rad_s = command.angular_rad_s;
  tick_end_.output_hash = hash_.value();
  tick_end_.perception_hash = perception_hash_.value();
  tick_end_.grid_hash = grid_hash_.value();
  tick_end_.slam_hash = slam_hash_.value();
  tick_end_.mission_hash = mission_hash_.value();
  tick_end_.motion_hash = motion_hash_.value();
}

}  // namespace sae::engine
