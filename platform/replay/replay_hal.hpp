#pragma once
// A Hal that feeds the engine from a log: every call must be the log's next record, of the same
// kind and with the same arguments (the IMU batch capacity, each drive command, each sleep
// deadline), and gets the logged result. The first call that differs is a divergence; from then
// on, and after the last tick the log holds (stop_feeding), every call gets a neutral answer (no
// new data) so the engine can finish its tick without the log.
#include <cstdint>
#include <memory>
#include <string>

#include "engine/tick_record.hpp"
#include "hal/hal.hpp"
#include "platform/replay/log_reader.hpp"

namespace sae::replay {

struct Divergence {
  std::uint64_t tick = 0;
  std::string field;  // "output_hash", "drive.command linear_m_s", "call order", ...
  std::uint64_t log_value = 0;
  std::uint64_t replay_value = 0;
  std::string detail;  // for a call-order difference: what the log has and what was called
  // The first of the tick's sub-hashes (perception, grid, slam, mission, motion) that differs.
  std::string sub_hash;  // empty: all agree
  std::uint64_t sub_hash_log = 0;
  std::uint64_t sub_hash_replay = 0;
};

class ReplayHal {
 public:
  explicit ReplayHal(const LogReader& log);
  ~ReplayHal();
  ReplayHal(const ReplayHal&) = delete;
  ReplayHal& operator=(const ReplayHal&) = delete;

  hal::Hal hal();

  // At the end of each replayed tick: checks the tick's calls are all used and compares the
  // engine's tick end with the log's. False on the first divergence (see divergence()).
  bool end_tick(const engine::TickEnd& replayed);
  // No more records: further calls get neutral answers and are not checked.
  void stop_feeding() { feeding_ = false; }
  // Records of the log no call has used (after the run: the engine stopped before the log did).
  std::size_t unused_records() const { return log_.entries().size() - cursor_; }
  void diverge_at_end();

  bool diverged() const { return diverged_; }
  const Divergence& divergence() const { return divergence_; }
  // A record that passed its CRC but does not decode (a log from a build with other devices).
  const Status& corruption() const { return corruption_; }
  std::uint64_t ticks_compared() const { return ticks_compared_; }

  // Used by the device classes.
  const LogEntry* expect(RecordType type, const char* call);
  template <class R>
  bool take(const LogEntry& entry, R& record) {
    const Status s = log_.decode(entry, record);
    if (!s) {
      if (corruption_) corruption_ = s;
      feeding_ = false;
      return false;
    }
    return true;
  }
  void diverge(const char* field, std::uint64_t log_value, std::uint64_t replay_value,
               std::string detail = "");
  hal::TimeNs last_now_ns = 0;

 private:
  struct Devices;
  const LogReader& log_;
  std::unique_ptr<Devices> devices_;
  std::size_t cursor_ = 0;
  std::uint64_t tick_ = 1;
  std::uint64_t ticks_compared_ = 0;
  bool feeding_ = true;
  bool diverged_ = false;
  Divergence divergence_;
  Status corruption_ = Status::ok();
};

}  // namespace sae::replay
