#pragma once
// The view score of a keyframe (the paper's: the number of features detected in its image) has two
// markers besides a count: -1, no image to score (no camera), and kViewScorePending, while the
// visual front-end is still extracting them (a few ticks after the keyframe). The snapshot the
// planners read carries these (fsm/planners/world_snapshot.hpp).
#include <cstdint>

namespace sae::algos {

constexpr std::int32_t kViewScoreNone = -1;
constexpr std::int32_t kViewScorePending = -2;

}  // namespace sae::algos
