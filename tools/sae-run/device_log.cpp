#include "tools/sae-run/device_log.hpp"

#include <algorithm>
#include <cstddef>

namespace sae::tools {

replay::RecordingOptions device_recording_options(const qcs605::BoardConfig& board) {
  // One tick may read a depth frame (16-bit) and a stereo pair (8-bit, two images); room for
  // two such ticks, and never less than the default.
  const auto pixels = [](const auto& k) {
    return static_cast<std::size_t>(std::max(k.width_px, 0)) *
           static_cast<std::size_t>(std::max(k.height_px, 0));
  };
  const std::size_t tick_bytes =
      2 * pixels(board.depth.info.intrinsics) + 2 * pixels(board.stereo.info.intrinsics);
  replay::RecordingOptions recording;
  recording.ring_bytes = std::max(recording.ring_bytes, 2 * tick_bytes + (64u << 10));
  return recording;
}

replay::LogMetadata device_log_metadata(const engine::EngineOptions& options,
                                        const std::string& strategy,
                                        const fsm::MissionOptions& mission_options,
                                        const qcs605::BoardConfig& board, double duration_s) {
  replay::LogMetadata metadata;
  metadata.build = replay::this_build();
  metadata.config.engine_config = engine::config_text(options);
  metadata.mission.strategy = strategy;
  metadata.mission.settings = fsm::mission_settings_text(mission_options);
  metadata.mission.footprint_radius_m = board.base.limits.footprint_radius_m;
  metadata.mission.time_limit_s = duration_s;
  metadata.run.backend = "qcs605";
  metadata.run.board = qcs605::board_keys(board);
  metadata.run.duration_s = duration_s;
  return metadata;
}

}  // namespace sae::tools
