// The "KEYF" section: the keyframes' ids, stamps, phases and map-frame poses (not their scans).
#include <string>

#include "algos/map_file/sections.hpp"

namespace sae::algos::map_file::detail {

Status write_keyframes(const algos::KeyframeStore& keyframes, ByteWriter& w) {
  w.u64(keyframes.size());
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const algos::Keyframe& k = keyframes[i];
    if (!finite_pose(k.pose))
      return Status::error("keyframe " + std::to_string(i) + " (id " + std::to_string(k.id) +
                           ") pose is not finite");
    w.u32(k.id);
    w.i64(k.stamp_ns);
    w.u8(k.phase);
    w.f64(k.pose.x);
    w.f64(k.pose.y);
    w.f64(k.pose.yaw);
  }
  return Status::ok();
}

Status read_keyframes(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                      FixedVector<MapKeyframe>& keyframes) {
  std::uint64_t count = 0;
  if (!s.in.u64(count)) return s.error("keyframe count truncated");
  if (count > caps.max_keyframes)
    return capacity_error(s, s.in.offset() - 8, count, "keyframes", "max_keyframes",
                          caps.max_keyframes);
  if (const Status st =
          s.expect_remaining(count * kKeyframeBytes, std::to_string(count) + " keyframes");
      !st)
    return st;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::size_t start = s.in.offset();
    MapKeyframe k;
    s.in.u32(k.id);
    s.in.i64(k.stamp_ns);
    s.in.u8(k.phase);
    s.in.f64(k.pose.x);
    s.in.f64(k.pose.y);
    s.in.f64(k.pose.yaw);
    if (!finite_pose(k.pose))
      return s.error_at(start, "keyframe " + std::to_string(i) + " (id " + std::to_string(k.id) +
                                   ") pose is not finite");
    if (version >= 3 && k.phase >= algos::kKeyframePhaseCount)
      return s.error_at(start + 12, "keyframe " + std::to_string(i) + " (id " +
                                        std::to_string(k.id) + ") phase " +
                                        std::to_string(k.phase) +
                                        " is not 0 (none), 1 (discovery) or 2 (refinement)");
    k.phase = phase_of(version, k.phase);
    keyframes.push_back(k);  // within capacity: count was checked
  }
  return Status::ok();
}

}  // namespace sae::algos::map_file::detail
