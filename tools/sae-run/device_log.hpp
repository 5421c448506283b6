#pragma once
// sae-run --record: the recording HAL's ring sized for the board's devices, and what a device
// run's log says about itself (backend qcs605, the board with every key, the configuration and the
// mission), so that sae-replay replays it on a desk. Shared with the test that records a run on
// the fake devices (tests/test_qcs605_recording.cpp).
#include <string>

#include "engine/engine_options.hpp"
#include "fsm/missions/mission_options.hpp"
#include "platform/qcs605/board.hpp"
#include "platform/replay/log_format.hpp"
#include "platform/replay/recording_hal.hpp"

namespace sae::tools {

replay::RecordingOptions device_recording_options(const qcs605::BoardConfig& board);

replay::LogMetadata device_log_metadata(const engine::EngineOptions& options,
                                        const std::string& strategy,
                                        const fsm::MissionOptions& mission_options,
                                        const qcs605::BoardConfig& board, double duration_s);

}  // namespace sae::tools
