#include "engine/sae_engine.hpp"

#include <algorithm>

#include "engine/engine.hpp"
#include "engine/exploration_mission.hpp"
#include "engine/run_settings.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/mission_options.hpp"
#include "fsm/missions/sae_mission.hpp"

namespace sae::engine {

struct EngineSettings::Options {
  EngineOptions engine;
  fsm::MissionOptions mission;
};

EngineSettings::EngineSettings() : options_(std::make_unique<Options>()) {}
EngineSettings::~EngineSettings() = default;
EngineSettings::EngineSettings(const EngineSettings& other)
    : options_(std::make_unique<Options>(*other.options_)) {}
EngineSettings& EngineSettings::operator=(const EngineSettings& other) {
  *options_ = *other.options_;
  return *this;
}

Status EngineSettings::apply_file(const std::string& path) {
  // Every key --list-settings prints, the mission's (explore.*, fe.*, sae.*) and the engine's.
  return read_config_lines(
      path, [this](const std::string& key, const std::string& value, const std::string& where) {
        return apply(key, value, where);
      });
}

Status EngineSettings::apply(const std::string& key, const std::string& value,
                             const std::string& where) {
  return apply_run_setting(key, value, where, options_->engine, options_->mission);
}

Status EngineSettings::validate() const {
  Status s = options_->engine.validate();
  if (s) s = options_->mission.validate();
  if (s) s = check_settings_together(options_->engine, options_->mission);
  return s;
}

std::string EngineSettings::keys() const {
  return run_settings_text(options_->engine, options_->mission);
}

double EngineSettings::control_rate_hz() const { return options_->engine.control_rate_hz; }

// Declared in the order they must be built: the missions before the engine that refers to one.
struct SaeEngine::Parts {
  fsm::SaeMission sae;
  fsm::FeMission fe;
  std::unique_ptr<Engine> engine;
};

SaeEngine::SaeEngine(std::unique_ptr<Parts> parts) : parts_(std::move(parts)) {}
SaeEngine::~SaeEngine() = default;

Status SaeEngine::create(hal::Hal hal, const EngineSettings& settings, const MissionChoice& choice,
                         std::unique_ptr<SaeEngine>& engine) {
  engine.reset();
  const EngineSettings::Options& options = *settings.options_;
  Status s = options.engine.validate();
  if (!s) return s.with_context("engine configuration");
  s = check_settings_together(options.engine, options.mission);
  if (!s) return s.with_context("configuration");
  if (!(choice.footprint_radius_m > 0.0))
    return Status::error("mission: footprint_radius_m must be > 0 m (the base's)");
  if (!(choice.time_limit_s > 0.0)) return Status::error("mission: time_limit_s must be > 0 s");
  auto parts = std::make_unique<Parts>();
  fsm::Mission* mission = nullptr;
  s = reserve_exploration_mission(choice.strategy == Exploration::sae ? "sae" : "fe",
                                  options.engine.map, options.mission, choice.footprint_radius_m,
                                  choice.time_limit_s, parts->sae, parts->fe, mission);
  if (!s) return s;
  parts->engine = std::make_unique<Engine>(hal, *mission);
  s = parts->engine->configure(options.engine);
  if (!s) return s.with_context("engine configuration");
  engine.reset(new SaeEngine(std::move(parts)));
  return Status::ok();
}

void SaeEngine::start() { parts_->engine->start(); }
void SaeEngine::pause() { parts_->engine->pause(); }
void SaeEngine::resume() { parts_->engine->resume(); }
void SaeEngine::stop() { parts_->engine->stop(); }
void SaeEngine::tick() { parts_->engine->tick(); }
void SaeEngine::run(double max_duration_s, TickObserver* observer) {
  parts_->engine->run(max_duration_s, observer);
}

EngineState SaeEngine::state() const { return parts_->engine->state(); }

EngineReport SaeEngine::report() const {
  const Engine& e = *parts_->engine;
  EngineReport r;
  r.state = e.state();
  r.pose_map = e.pose();
  r.distance_m = e.distance_m();
  r.keyframes = e.keyframes().size();
  r.output_hash = e.output_hash();
  r.last_command = e.last_command();
  r.mission_ended = e.mission().state() != fsm::MissionState::running;
  r.mission_succeeded = e.mission().state() == fsm::MissionState::succeeded;
  r.termination = e.mission().termination();
  return r;
}

const EngineCounters& SaeEngine::counters() const { return parts_->engine->counters(); }
const TickStatistics& SaeEngine::statistics() const { return parts_->engine->statistics(); }
std::size_t SaeEngine::reserved_bytes() const { return parts_->engine->budget().total_bytes(); }
std::size_t SaeEngine::budget_bytes() const { return parts_->engine->budget().budget_bytes(); }
std::string SaeEngine::budget_table() const { return parts_->engine->budget().table(); }

}  // namespace sae::engine
