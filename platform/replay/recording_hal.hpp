#pragma once
// Recording around any backend: a Hal whose devices pass every call to the backend's and write
// the call and its result into a RecordRing (reserved at start-up; the engine lists it in its
// memory budget through Engine::add_external_reservation). During the tick the wrappers only
// copy into the ring; between ticks end_tick() adds the tick's end record and drains the ring to
// the file, so the tick never waits on I/O and never allocates.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "hal/hal.hpp"
#include "platform/replay/record_ring.hpp"

namespace sae::replay {

struct RecordingOptions {
  // Must hold one tick's records (a stereo pair is 2 x width x height bytes); a full ring drops
  // records, marked in the log, and never blocks.
  std::size_t ring_bytes = 1u << 20;
  Status validate(const hal::StereoCameraInfo& stereo, const hal::DepthSensorInfo& depth) const;
};

class RecordingHal {
 public:
  explicit RecordingHal(hal::Hal inner);
  ~RecordingHal();
  RecordingHal(const RecordingHal&) = delete;
  RecordingHal& operator=(const RecordingHal&) = delete;

  // Start-up: reserves the ring.
  Status reserve(const RecordingOptions& options);
  // The devices to give the engine.
  hal::Hal hal();
  const RecordRing& ring() const { return ring_; }

  // Start-up: creates the file and writes the header and the metadata records (the devices
  // record is filled here from the backend's info() and limits()).
  Status open(const std::string& path, LogMetadata metadata);
  // Between ticks: the tick's end record, then everything in the ring to the file.
  Status end_tick(const engine::TickEnd& end);
  // After the run: the calls made after the last tick, then closes the file.
  Status close();
  std::uint64_t bytes_written() const { return bytes_written_; }

  // The ring as the device wrappers see it (public for them).
  RecordRing& ring_for_devices() { return ring_; }

 private:
  struct Devices;
  Status end_tick_drain();
  hal::Hal inner_;
  RecordRing ring_;
  std::unique_ptr<Devices> devices_;
  std::FILE* file_ = nullptr;
  std::vector<char> file_buffer_;
  std::string path_;
  std::uint64_t bytes_written_ = 0;
  Status status_ = Status::ok();
};

// A TickObserver that ends each tick's recording and then calls the tool's own observer.
class RecordingObserver final : public engine::TickObserver {
 public:
  RecordingObserver(RecordingHal& recording, const engine::Engine& engine,
                    engine::TickObserver* next)
      : recording_(recording), engine_(engine), next_(next) {}
  void after_tick(hal::TimeNs now_ns) override {
    if (status) status = recording_.end_tick(engine_.tick_end());
    if (next_ != nullptr) next_->after_tick(now_ns);
  }
  Status status = Status::ok();  // the first write error

 private:
  RecordingHal& recording_;
  const engine::Engine& engine_;
  engine::TickObserver* next_;
};

}  // namespace sae::replay
