// Fuzzes the replay log reader (LogReader::open, then decode of every indexed record) on
// arbitrary bytes. abort() on any violated invariant: a refusal names the input; an accepted log
// indexes only known per-tick records whose tick-end positions hold tick_end records, and every
// record either decodes or is refused with a message naming the input.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "platform/replay/log_reader.hpp"

using namespace sae;
using namespace sae::replay;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

template <class R>
void decode_or_refuse(const LogReader& log, const LogEntry& e, R& record) {
  const Status s = log.decode(e, record);
  if (!s) require(s.message().find("fuzz-input") != std::string::npos);
}

// The same into a fresh record of a type that needs no storage of the caller's.
template <class R>
void decode_fresh_or_refuse(const LogReader& log, const LogEntry& e) {
  R record;
  decode_or_refuse(log, e, record);
}

// The per-tick records that need no storage of the caller's, by type.
struct FreshDecoder {
  RecordType type;
  void (*decode)(const LogReader&, const LogEntry&);
};
constexpr FreshDecoder kFreshDecoders[] = {
    {RecordType::clock_now, decode_fresh_or_refuse<ClockNowRecord>},
    {RecordType::clock_sleep, decode_fresh_or_refuse<ClockSleepRecord>},
    {RecordType::odometry_read, decode_fresh_or_refuse<OdometryReadRecord>},
    {RecordType::bumper, decode_fresh_or_refuse<BumperRecord>},
    {RecordType::command, decode_fresh_or_refuse<CommandRecord>},
    {RecordType::tick_end, decode_fresh_or_refuse<TickEndRecord>},
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  LogReader log;
  const Status s = log.open(std::vector<std::uint8_t>(data, data + size), "fuzz-input");
  if (!s) {
    require(s.message().find("fuzz-input") != std::string::npos);
    return 0;
  }
  require(log.complete_ticks() <= log.entries().size());
  for (std::uint64_t t = 1; t <= log.complete_ticks(); ++t)
    require(log.entries()[log.tick_end_entry(t)].type ==
            static_cast<std::uint16_t>(RecordType::tick_end));
  if (log.truncated()) require(log.truncated_at() < size);
  // Frames sized from the devices record, as the engine would allocate them (bounded here).
  const DevicesRecord& devices = log.metadata().devices;
  const auto pixels = [](int w, int h) {
    return w > 0 && h > 0 && static_cast<long long>(w) * h <= (1 << 20);
  };
  hal::DepthFrame depth;
  if (pixels(devices.depth.intrinsics.width_px, devices.depth.intrinsics.height_px))
    depth.allocate(devices.depth.intrinsics);
  hal::StereoFrame stereo;
  if (pixels(devices.stereo.intrinsics.width_px, devices.stereo.intrinsics.height_px))
    stereo.allocate(devices.stereo.intrinsics);
  std::vector<hal::ImuSample> samples(256);
  for (const LogEntry& e : log.entries()) {
    require(is_known_record_type(e.type));
    const RecordType type = static_cast<RecordType>(e.type);
    if (type == RecordType::imu_read) {
      ImuReadRecord r;
      r.samples = samples.data();
      r.samples_capacity = samples.size();
      decode_or_refuse(log, e, r);
      require(r.count <= samples.size() || !log.decode(e, r));
    } else if (type == RecordType::depth_read) {
      DepthReadRecord r{1, &depth};
      decode_or_refuse(log, e, r);
    } else if (type == RecordType::stereo_read) {
      StereoReadRecord r{1, &stereo};
      decode_or_refuse(log, e, r);
    } else {
      const FreshDecoder* decoder = nullptr;
      for (const FreshDecoder& d : kFreshDecoders)
        if (d.type == type) decoder = &d;
      // Metadata and markers are never indexed as tick records.
      if (decoder == nullptr) std::abort();
      decoder->decode(log, e);
    }
  }
  return 0;
}
