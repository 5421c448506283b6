#include "platform/replay/replay_hal.hpp"

#include <cstring>

namespace sae::replay {

namespace {

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, 8);
  return b;
}

hal::ReadResult result_of(std::uint8_t code) {
  return code == 0   ? hal::ReadResult::new_data
         : code == 1 ? hal::ReadResult::no_new_data
                     : hal::ReadResult::fault;
}

class ReplayClock final : public hal::Clock {
 public:
  explicit ReplayClock(ReplayHal& replay) : replay_(replay) {}
  hal::TimeNs now_ns() const override {
    const LogEntry* e = replay_.expect(RecordType::clock_now, "clock.now_ns");
    ClockNowRecord r;
    if (e != nullptr && replay_.take(*e, r)) replay_.last_now_ns = r.now_ns;
    return replay_.last_now_ns;
  }
  void sleep_until_ns(hal::TimeNs deadline_ns) override {
    const LogEntry* e = replay_.expect(RecordType::clock_sleep, "clock.sleep_until_ns");
    ClockSleepRecord r;
    if (e != nullptr && replay_.take(*e, r) && r.deadline_ns != deadline_ns)
      replay_.diverge("clock.sleep_until_ns deadline_ns", static_cast<std::uint64_t>(r.deadline_ns),
                      static_cast<std::uint64_t>(deadline_ns));
  }

 private:
  ReplayHal& replay_;
};

// The depth sensor and the stereo camera: a read takes its record, frame and all, from the log.
template <class Device, class Info, class Frame, class Record>
class ReplayFrameDevice final : public Device {
 public:
  ReplayFrameDevice(ReplayHal& replay, const Info& info, const char* call)
      : replay_(replay), info_(info), call_(call) {}
  Info info() const override { return info_; }
  hal::ReadResult read(Frame& frame) override {
    Record r{1, &frame};
    const LogEntry* e = replay_.expect(type_of(r), call_);
    if (e == nullptr || !replay_.take(*e, r)) return hal::ReadResult::no_new_data;
    return result_of(r.result);
  }

 private:
  ReplayHal& replay_;
  Info info_;
  const char* call_;  // "depth.read": how a divergence names the call
};
using ReplayDepth =
    ReplayFrameDevice<hal::DepthSensor, hal::DepthSensorInfo, hal::DepthFrame, DepthReadRecord>;
using ReplayStereo =
    ReplayFrameDevice<hal::StereoCamera, hal::StereoCameraInfo, hal::StereoFrame, StereoReadRecord>;

class ReplayImu final : public hal::Imu {
 public:
  ReplayImu(ReplayHal& replay, const hal::ImuInfo& info) : replay_(replay), info_(info) {}
  hal::ImuInfo info() const override { return info_; }
  std::size_t read(hal::ImuSample* out, std::size_t capacity) override {
    const LogEntry* e = replay_.expect(RecordType::imu_read, "imu.read");
    ImuReadRecord r;
    r.samples = out;
    r.samples_capacity = capacity;
    if (e == nullptr || !replay_.take(*e, r)) return 0;
    if (r.capacity != capacity) replay_.diverge("imu.read capacity", r.capacity, capacity);
    return r.count;
  }

 private:
  ReplayHal& replay_;
  hal::ImuInfo info_;
};

class ReplayDrive final : public hal::BaseDrive {
 public:
  ReplayDrive(ReplayHal& replay, const hal::BaseLimits& limits)
      : replay_(replay), limits_(limits) {}
  hal::BaseLimits limits() const override { return limits_; }
  void command(const hal::VelocityCommand& command) override {
    const LogEntry* e = replay_.expect(RecordType::command, "drive.command");
    CommandRecord r;
    if (e == nullptr || !replay_.take(*e, r)) return;
    if (bits(r.command.linear_m_s) != bits(command.linear_m_s))
      replay_.diverge("drive.command linear_m_s", bits(r.command.linear_m_s),
                      bits(command.linear_m_s));
    else if (bits(r.command.angular_rad_s) != bits(command.angular_rad_s))
      replay_.diverge("drive.command angular_rad_s", bits(r.command.angular_rad_s),
                      bits(command.angular_rad_s));
  }
  hal::ReadResult read_odometry(hal::WheelOdometry& odometry) override {
    const LogEntry* e = replay_.expect(RecordType::odometry_read, "drive.read_odometry");
    OdometryReadRecord r;
    if (e == nullptr || !replay_.take(*e, r)) return hal::ReadResult::no_new_data;
    odometry = r.odometry;
    return result_of(r.result);
  }
  hal::BumperState bumper() const override {
    const LogEntry* e = replay_.expect(RecordType::bumper, "drive.bumper");
    BumperRecord r;
    if (e == nullptr || !replay_.take(*e, r)) return {};
    return hal::BumperState{r.pressed != 0};
  }

 private:
  ReplayHal& replay_;
  hal::BaseLimits limits_;
};

}  // namespace

struct ReplayHal::Devices {
  Devices(ReplayHal& replay, const DevicesRecord& d)
      : clock(replay),
        depth(replay, d.depth, "depth.read"),
        imu(replay, d.imu),
        drive(replay, d.limits),
        stereo(replay, d.stereo, "stereo.read") {}
  ReplayClock clock;
  ReplayDepth depth;
  ReplayImu imu;
  ReplayDrive drive;
  ReplayStereo stereo;
};

ReplayHal::ReplayHal(const LogReader& log) : log_(log) {
  devices_ = std::make_unique<Devices>(*this, log.metadata().devices);
}
ReplayHal::~ReplayHal() = default;

hal::Hal ReplayHal::hal() {
  return hal::Hal{devices_->clock, devices_->depth, devices_->imu, devices_->drive,
                  devices_->stereo};
}

void ReplayHal::diverge(const char* field, std::uint64_t log_value, std::uint64_t replay_value,
                        std::string detail) {
  if (diverged_) return;
  diverged_ = true;
  feeding_ = false;
  divergence_.tick = tick_;
  divergence_.field = field;
  divergence_.log_value = log_value;
  divergence_.replay_value = replay_value;
  divergence_.detail = std::move(detail);
}

const LogEntry* ReplayHal::expect(RecordType type, const char* call) {
  if (!feeding_) return nullptr;
  const auto wanted = static_cast<std::uint16_t>(type);
  if (cursor_ >= log_.entries().size()) {
    diverge("call order", 0, wanted, std::string("the log has ended; the engine called ") + call);
    return nullptr;
  }
  const LogEntry& e = log_.entries()[cursor_];
  if (e.type != wanted) {
    diverge("call order", e.type, wanted,
            std::string("the log has ") + record_type_name(e.type) + " (" + log_.where(e) +
                "); the engine called " + call);
    return nullptr;
  }
  ++cursor_;
  return &e;
}

void ReplayHal::diverge_at_end() {
  if (diverged_ || cursor_ >= log_.entries().size()) return;
  const LogEntry& e = log_.entries()[cursor_];
  tick_ = e.tick;
  diverge("call order", e.type, 0,
          std::string("the engine stopped; the log goes on with ") + record_type_name(e.type) +
              " (" + log_.where(e) + ")");
}

bool ReplayHal::end_tick(const engine::TickEnd& replayed) {
  if (!corruption_) return false;
  if (tick_ > log_.complete_ticks()) {
    diverge("tick", log_.complete_ticks(), replayed.tick,
            "the engine ran a tick the log does not hold");
    return false;
  }
  const std::size_t end_index = log_.tick_end_entry(tick_);
  if (!diverged_ && cursor_ != end_index) {
    const LogEntry& e = log_.entries()[cursor_];
    diverge("call order", e.type, static_cast<std::uint16_t>(RecordType::tick_end),
            std::string("the log has ") + record_type_name(e.type) + " (" + log_.where(e) +
                "); the engine ended its tick");
  }
  TickEndRecord logged;
  const Status s = log_.decode(log_.entries()[end_index], logged);
  if (!s) {
    corruption_ = s;
    return false;
  }
  const engine::TickEnd& l = logged.end;
  const engine::TickEnd& r = replayed;
  struct Field {
    const char* name;
    std::uint64_t log, replay;
  };
  const Field main[] = {
      {"tick", l.tick, r.tick},
      {"now_ns", static_cast<std::uint64_t>(l.now_ns), static_cast<std::uint64_t>(r.now_ns)},
      {"engine_state", l.engine_state, r.engine_state},
      {"mission_state", l.mission_state, r.mission_state},
      {"linear_m_s", bits(l.linear_m_s), bits(r.linear_m_s)},
      {"angular_rad_s", bits(l.angular_rad_s), bits(r.angular_rad_s)},
      {"output_hash", l.output_hash, r.output_hash},
  };
  const Field sub[] = {
      {"perception_hash", l.perception_hash, r.perception_hash},
      {"grid_hash", l.grid_hash, r.grid_hash},
      {"slam_hash", l.slam_hash, r.slam_hash},
      {"mission_hash", l.mission_hash, r.mission_hash},
      {"motion_hash", l.motion_hash, r.motion_hash},
  };
  for (const Field& f : main)
    if (f.log != f.replay) {
      diverge(f.name, f.log, f.replay);
      break;
    }
  const Field* first_sub = nullptr;
  for (const Field& f : sub)
    if (f.log != f.replay) {
      first_sub = &f;
      break;
    }
  if (first_sub != nullptr) diverge(first_sub->name, first_sub->log, first_sub->replay);
  if (diverged_ && divergence_.tick == tick_ && divergence_.sub_hash.empty() && first_sub) {
    divergence_.sub_hash = first_sub->name;
    divergence_.sub_hash_log = first_sub->log;
    divergence_.sub_hash_replay = first_sub->replay;
  }
  ++ticks_compared_;
  if (diverged_) return false;
  cursor_ = end_index + 1;
  ++tick_;
  return true;
}

}  // namespace sae::replay
