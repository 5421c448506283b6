#include "fsm/sae_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace sae::fsm {

Status SaeOptions::validate() const {
  const Status e = explorer.validate();
  if (!e) return e.with_context("sae");
  const Status g = goal_loop.validate();
  if (!g) return g.with_context("sae");
  ValidationReport r("sae mission");
  r.require_range("max_discovery_s", max_discovery_s, 1.0, 1e6, "s");
  r.require_range("goal_position_tolerance_m", goal_position_tolerance_m, 0.01, 2.0, "m");
  r.require_range("goal_yaw_tolerance_rad", goal_yaw_tolerance_rad, 0.01, kPi, "rad");
  r.require(view_score_threshold >= 0,
            "view_score_threshold must be >= 0 features (-1 is the "
            "'not scored' marker of the snapshot)");
  r.require_range("lighthouse_spacing_m", lighthouse_spacing_m, 0.1, 100.0, "m");
  r.require(max_lighthouses >= 1 && max_lighthouses <= 4096,
            "max_lighthouses must be within [1, 4096]");
  r.require(max_keyframes_per_lighthouse >= 1 && max_keyframes_per_lighthouse <= 4096,
            "max_keyframes_per_lighthouse must be within [1, 4096]");
  r.require(lighthouse_turns >= 1 && lighthouse_turns <= 4,
            "lighthouse_turns must be within [1, 4] turns");
  r.require(home_extra_turns >= 0 && home_extra_turns <= 4,
            "home_extra_turns must be within [0, 4] turns");
  r.require_range("rotation_rate_rad_s", rotation_rate_rad_s, 0.05, 3.0, "rad/s");
  r.require_range("rotation_yaw_tolerance_rad", rotation_yaw_tolerance_rad, 0.01, 1.0, "rad");
  r.require_range("lighthouse_position_tolerance_m", lighthouse_position_tolerance_m, 0.01, 2.0,
                  "m");
  r.require_range("snapshot_wait_s", snapshot_wait_s, 0.0, 60.0, "s");
  r.require_range("T0_s", T0_s, 1.0, 1e6, "s");
  r.require_range("gamma", gamma, 1.0, 10.0, "(factor)");
  r.require(std::isfinite(uncertainty_threshold_m2) && uncertainty_threshold_m2 > 0.0,
            "uncertainty_threshold_m2 must be finite and > 0 m^2");
  r.require_range("uncertainty_rearm_fraction", uncertainty_rearm_fraction, 0.0, 1.0, "(fraction)");
  r.require_range("min_uncertainty_interval_s", min_uncertainty_interval_s, 0.0, 1e6, "s");
  r.require_range("loop_closure_window_s", loop_closure_window_s, 0.0, 600.0, "s");
  r.require_range("ggs_vertex_skip_distance_m", ggs_vertex_skip_distance_m, 0.0, 100.0, "m");
  r.require_range("ggs_snap_radius_m", ggs_snap_radius_m, 0.0, 20.0, "m");
  r.require(ggs_max_vertices >= 1 && ggs_max_vertices <= 65536,
            "ggs_max_vertices must be within [1, 65536]");
  r.require_range("ggs_position_tolerance_m", ggs_position_tolerance_m, 0.01, 2.0, "m");
  r.require_range("home_position_tolerance_m", home_position_tolerance_m, 0.01, 2.0, "m");
  r.require_range("home_yaw_tolerance_rad", home_yaw_tolerance_rad, 0.01, kPi, "rad");
  r.require(max_home_attempts >= 1 && max_home_attempts <= 100,
            "max_home_attempts must be within [1, 100]");
  r.require(max_step_attempts >= 1 && max_step_attempts <= 100,
            "max_step_attempts must be within [1, 100]");
  r.require(max_consecutive_motion_failures >= 1 && max_consecutive_motion_failures <= 1000,
            "max_consecutive_motion_failures must be within [1, 1000]");
  r.require(max_consecutive_invalid_inputs >= 1 && max_consecutive_invalid_inputs <= 1000,
            "max_consecutive_invalid_inputs must be within [1, 1000] ticks");
  r.require(max_keyframes >= 1 && max_keyframes <= 16777216,
            "max_keyframes must be within [1, 16777216]");
  r.require(transition_log_capacity >= 1 && transition_log_capacity <= 1000000,
            "transition_log_capacity must be within [1, 1000000] entries");
  r.require(max_steps_per_tick >= 1 && max_steps_per_tick <= 16,
            "max_steps_per_tick must be within [1, 16]");
  return r.status();
}

double SaeOptions::home_rotation_rad() const {
  return 2.0 * kPi * static_cast<double>(lighthouse_turns + home_extra_turns);
}
double SaeOptions::lighthouse_rotation_rad() const {
  return 2.0 * kPi * static_cast<double>(lighthouse_turns);
}

namespace {

struct SaeKey {
  const char* name;
  double* (*real)(SaeOptions&);
  std::int32_t* (*integer)(SaeOptions&);
};
#define SAE_REAL_KEY(key, field)                                    \
  {                                                                 \
    key, [](SaeOptions& o) -> double* { return &o.field; }, nullptr \
  }
#define SAE_INT_KEY(key, field)                                           \
  {                                                                       \
    key, nullptr, [](SaeOptions& o) -> std::int32_t* { return &o.field; } \
  }
const SaeKey kSaeKeys[] = {
    SAE_REAL_KEY("sae.beta", explorer.cost.beta_m_per_rad),
    SAE_REAL_KEY("sae.zeta", explorer.cost.zeta_m),
    SAE_REAL_KEY("sae.reevaluation_period_s", goal_loop.reevaluation_period_s),
    SAE_REAL_KEY("sae.max_discovery_s", max_discovery_s),
    SAE_INT_KEY("sae.view_score_threshold", view_score_threshold),
    SAE_REAL_KEY("sae.lighthouse_spacing_m", lighthouse_spacing_m),
    SAE_INT_KEY("sae.lighthouse_turns", lighthouse_turns),
    SAE_INT_KEY("sae.home_extra_turns", home_extra_turns),
    SAE_REAL_KEY("sae.rotation_rate_rad_s", rotation_rate_rad_s),
    SAE_REAL_KEY("sae.T0_s", T0_s),
    SAE_REAL_KEY("sae.gamma", gamma),
    SAE_REAL_KEY("sae.uncertainty_threshold_m2", uncertainty_threshold_m2),
    SAE_REAL_KEY("sae.min_uncertainty_interval_s", min_uncertainty_interval_s),
    SAE_REAL_KEY("sae.loop_closure_window_s", loop_closure_window_s),
    SAE_REAL_KEY("sae.ggs_vertex_skip_distance_m", ggs_vertex_skip_distance_m),
    SAE_REAL_KEY("sae.ggs_snap_radius_m", ggs_snap_radius_m),
    SAE_REAL_KEY("sae.home_position_tolerance_m", home_position_tolerance_m),
};
#undef SAE_REAL_KEY
#undef SAE_INT_KEY

}  // namespace

Status apply_sae_setting(const std::string& key, const std::string& value, SaeOptions& options,
                         const std::string& where) {
  for (const SaeKey& k : kSaeKeys) {
    if (key != k.name) continue;
    char* end = nullptr;
    errno = 0;
    if (k.real != nullptr) {
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not a finite number");
      *k.real(options) = v;
    } else {
      const long v = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0' || errno == ERANGE || v < -2147483647L || v > 2147483647L)
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not a whole number");
      *k.integer(options) = static_cast<std::int32_t>(v);
    }
    return Status::ok();
  }
  return Status::error(where + ": unknown setting '" + key +
                       "' (sae-sim --list-settings lists them)");
}

namespace {
std::string sae_lines(const SaeOptions& options, const char* real_format) {
  SaeOptions copy = options;
  std::string out;
  char buffer[160];
  for (const SaeKey& k : kSaeKeys) {
    if (k.real != nullptr)
      std::snprintf(buffer, sizeof buffer, real_format, k.name, *k.real(copy));
    else
      std::snprintf(buffer, sizeof buffer, "%s = %d\n", k.name, *k.integer(copy));
    out += buffer;
  }
  return out;
}

}  // namespace

std::string sae_setting_keys(const SaeOptions& options) { return sae_lines(options, "%s = %g\n"); }
std::string sae_setting_text(const SaeOptions& options) {
  return sae_lines(options, "%s = %.17g\n");
}

}  // namespace sae::fsm
