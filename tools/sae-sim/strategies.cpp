#include "tools/sae-sim/strategies.hpp"

#include <algorithm>
#include <cstdint>

#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/navigate_mission.hpp"
#include "fsm/missions/route_mission.hpp"
#include "tools/common/route.hpp"
#include "tools/common/settings.hpp"
#include "tools/sae-sim/navigation.hpp"
#include "tools/sae-sim/run_summary.hpp"

namespace sae::tools::sae_sim {

Status Strategy::run(RunContext& run) {
  if (run.recording != nullptr) {
    replay::RecordingObserver recording_observer(*run.recording, run.engine, &run.recorder);
    run.engine.run(run.duration_s, &recording_observer);
    Status recorded = recording_observer.status;
    if (recorded) recorded = run.recording->close();
    return recorded;
  }
  run.engine.run(run.duration_s, &run.recorder);
  return Status::ok();
}

void Strategy::add_to_overlay(const engine::Engine&, MapOverlay&) const {}

Status Strategy::write_pictures(const std::string&, const RunResult&) const { return Status::ok(); }

void Strategy::judge_end(bool&, std::string&) const {}

void Strategy::write_summary(JsonWriter&, const RunResult&) const {}

namespace {

// SAE and FE: a frontier explorer, whose frontiers and plan the map picture shows and whose
// search capacities summary.json reports.
class ExplorationStrategy : public Strategy {
 public:
  Status set_up(StrategySetup& setup) override {
    // What a replay log records for the mission: every explore.*, fe.* and sae.* value.
    settings_ = fsm::mission_settings_text(setup.mission_options);
    return reserve_exploration_mission(name(), setup.options.map, setup.mission_options,
                                       setup.sim_options.robot.footprint_radius_m, setup.duration_s,
                                       sae_, fe_, mission_);
  }
  std::string mission_settings() const override { return settings_; }
  fsm::Mission& mission() override { return *mission_; }
  void add_to_overlay(const engine::Engine& engine, MapOverlay& overlay) const override {
    const auto& detector = explorer().detector();
    for (std::size_t f = 0; f < detector.frontier_count(); ++f)
      for (std::size_t k = 0; k < detector.frontier(f).cell_count; ++k)
        overlay.frontier_cells.push_back(
            engine.map().center_of(detector.frontier_cell(detector.frontier(f), k)));
    for (const auto& p : engine.active_plan().path) overlay.planned_path.push_back(p);
  }

 protected:
  virtual const fsm::FrontierExplorer& explorer() const = 0;
  // How much of the explorer's per-search capacities the run used.
  void write_planner_use(JsonWriter& json) const {
    json.begin_object("planner")
        .value("open_list_peak",
               static_cast<std::uint64_t>(explorer().planner().peak_open_entries()))
        .value("open_list_capacity",
               static_cast<std::uint64_t>(explorer().planner().open_list_capacity()))
        .end_object();
  }

  fsm::SaeMission sae_;
  fsm::FeMission fe_;
  fsm::Mission* mission_ = nullptr;
  std::string settings_;
};

class SaeStrategy final : public ExplorationStrategy {
 public:
  const char* name() const override { return "sae"; }
  void add_to_overlay(const engine::Engine& engine, MapOverlay& overlay) const override {
    const auto& lighthouses = sae_.lighthouses();
    for (std::size_t i = 0; i < lighthouses.size(); ++i)
      overlay.lighthouses.push_back(lighthouses[i].position);
    for (const auto& c : lighthouses.connections())
      overlay.lighthouse_connections.push_back({c.from, c.to});
    for (const auto& v : sae_.ggs().vertices()) overlay.hull.push_back(v.hull_point);
    for (const auto& p : sae_.ggs().route()) overlay.ggs_route.push_back(p);
    ExplorationStrategy::add_to_overlay(engine, overlay);
  }
  void judge_end(bool& mission_completed, std::string&) const override {
    mission_completed = mission_completed && sae_.statistics().refinement.ended;
  }
  void write_summary(JsonWriter& json, const RunResult&) const override {
    write_sae_summary(json, sae_);
    write_planner_use(json);
  }

 private:
  const fsm::FrontierExplorer& explorer() const override { return sae_.explorer(); }
  std::string settings_;
};

class FeStrategy final : public ExplorationStrategy {
 public:
  const char* name() const override { return "fe"; }
  void add_to_overlay(const engine::Engine& engine, MapOverlay& overlay) const override {
    ExplorationStrategy::add_to_overlay(engine, overlay);
    for (const auto& v : fe_.explorer().viewpoints().viewpoints())
      if (v.status == algos::ViewpointStatus::valid) overlay.viewpoints.push_back(v.pose);
    overlay.has_goal = fe_.has_goal();
    overlay.goal = fe_.goal().pose;
  }
  void judge_end(bool& mission_completed, std::string& termination) const override {
    const std::string end = fe_.exploration_end();
    mission_completed = mission_completed && end.rfind("exploration complete", 0) == 0;
    termination =
        (end.empty() ? std::string("time limit during exploration") : end) + "; " + termination;
  }
  void write_summary(JsonWriter& json, const RunResult&) const override {
    json.value("exploration_time_s", fe_.statistics().exploration_time_s);
    write_goal_statistics(json, fe_.goal_statistics());
    write_planner_use(json);
  }

 private:
  const fsm::FrontierExplorer& explorer() const override { return fe_.explorer(); }
};

// A scripted tour of the true world.
class RouteStrategy final : public Strategy {
 public:
  const char* name() const override { return "route"; }
  Status set_up(StrategySetup& setup) override {
    Status s = route_.reserve(fsm::RouteOptions{});
    if (!s) return s;
    tour_ = scripted_tour(setup.sim.world(), TourOptions{});
    if (tour_.size() < 2)
      return Status::error("world " + setup.world_name + ": no route from the start pose");
    return route_.set_route(tour_.data(), tour_.size());
  }
  fsm::Mission& mission() override { return route_; }
  const std::vector<Point2>& waypoints() const override { return tour_; }

 private:
  fsm::RouteMission route_;
  std::vector<Point2> tour_;
};

// Localisation against the saved map: guided relocalisation of every keyframe, applied to the
// pose, through the relocalisation test's poses and home.
class NavigateStrategy final : public Strategy {
 public:
  const char* name() const override { return "navigate"; }
  Status set_up(StrategySetup& setup) override {
    // The live loop closures are off (a relocalisation is the closure here, and an optimisation
    // of the live graph would undo the correction).
    setup.options.relocalisation.guided_search = true;
    setup.options.relocalisation.correct_pose = true;
    setup.options.visual.loop_closure_enabled = false;
    fsm::NavigateOptions nav;
    nav.explorer = setup.mission_options.exploration.explorer;
    nav.explorer.costmap.footprint_radius_m = setup.sim_options.robot.footprint_radius_m;
    algos::OccupancyGrid geometry;
    Status s = geometry.reserve(setup.options.map);
    if (s) s = navigate_.reserve(nav, geometry);
    if (!s) return s.with_context("navigate mission");
    // The relocalisation test's poses (world frame) in the map frame: the run starts at home.
    const ExplorableArea goal_area = explorable_area(setup.sim.world(), CoverageOptions{});
    for (const Pose2& p : fixed_test_poses(setup.sim.world(), goal_area,
                                           static_cast<std::size_t>(setup.navigate_poses),
                                           setup.sim_options.robot.footprint_radius_m + 0.15))
      goals_.push_back(setup.sim.true_start_pose().inverse().compose(p));
    return navigate_.set_goals(goals_.data(), goals_.size());
  }
  fsm::Mission& mission() override { return navigate_; }
  Status run(RunContext& run) override {
    navigation_ =
        std::make_unique<NavigationObserver>(run.engine, run.sim, navigate_, run.recorder, goals_);
    run.engine.run(run.duration_s, navigation_.get());
    return Status::ok();
  }
  Status write_pictures(const std::string& dir, const RunResult& result) const override {
    std::vector<Pose2> route_map;
    route_map.reserve(result.recorder.truth.size());
    for (const auto& p : result.recorder.truth)
      route_map.push_back(result.sim.true_start_pose().inverse().compose(p));
    return write_relocalisation_heatmap(dir + "relocalisation_heatmap.png", result.saved_map.grid(),
                                        route_map, result.engine.relocaliser(),
                                        result.recorder.keyframe_truth,
                                        result.recorder.keyframe_distance_m);
  }
  void judge_end(bool& mission_completed, std::string&) const override {
    mission_completed = mission_completed && navigate_.statistics().home_reached;
  }
  void write_summary(JsonWriter& json, const RunResult& result) const override {
    write_navigation_summary(json, result.engine, result.saved_map, navigate_, *navigation_,
                             result.recorder.keyframe_truth, result.recorder.keyframe_distance_m,
                             result.return_home_error_m, result.sim.collisions(),
                             result.control_period_s);
  }

 private:
  fsm::NavigateMission navigate_;
  std::vector<Pose2> goals_;
  std::unique_ptr<NavigationObserver> navigation_;
};

// The relocalisation test: the robot is set down at poses fixed by the world and relocalises
// each against the loaded map.
class RelocaliseStrategy final : public Strategy {
 public:
  explicit RelocaliseStrategy(std::uint64_t poses) : poses_(poses) {}
  const char* name() const override { return "relocalise"; }
  Status set_up(StrategySetup& setup) override {
    // The robot only stands where it is set down; closures between teleported keyframes would
    // join places the odometry never connected.
    setup.options.visual.loop_closure_enabled = false;
    return Status::ok();
  }
  fsm::Mission& mission() override { return hold_; }
  Status run(RunContext& run) override {
    const std::vector<Pose2> poses =
        fixed_test_poses(run.sim.world(), run.area, static_cast<std::size_t>(poses_),
                         run.sim_options.robot.footprint_radius_m + 0.15);
    probe_ = std::make_unique<RelocalisationProbe>(run.engine, run.sim, run.recorder, poses);
    // Enough simulated time for every query to see the whole saved map (one window per tick),
    // whatever --duration-s says.
    const double per_pose_s =
        0.1 * (static_cast<double>(run.saved_map.features().size() /
                                       std::max<std::size_t>(
                                           run.options.relocalisation.saved_keyframes_per_tick, 1) +
                                   1) +
               40.0);
    run.engine.run(30.0 + per_pose_s * static_cast<double>(poses.size()), probe_.get());
    return Status::ok();
  }
  Status write_pictures(const std::string& dir, const RunResult& result) const override {
    // The relocalisation picture: the saved map (left) and the truth (right) with every test pose
    // coloured by its outcome. The teleported robot's own trajectory means nothing here.
    MapOverlay poses;
    for (const auto& o : probe_->outcomes)
      poses.test_poses.push_back({o.truth, !o.relocalised ? MapOverlay::PoseOutcome::failed
                                           : o.wrong      ? MapOverlay::PoseOutcome::wrong
                                                          : MapOverlay::PoseOutcome::correct});
    return write_map_png(dir + "relocalisation.png", result.saved_map.grid(), {},
                         result.sim.world(), {}, poses);
  }
  void write_summary(JsonWriter& json, const RunResult&) const override {
    std::uint64_t correct = 0, wrong = 0, failed = 0, no_query = 0;
    for (const auto& o : probe_->outcomes) {
      if (!o.queried) ++no_query;
      if (o.relocalised && !o.wrong) ++correct;
      if (o.relocalised && o.wrong) ++wrong;
      if (!o.relocalised) ++failed;
    }
    json.begin_object("relocalisation_test")
        .value("poses", static_cast<std::uint64_t>(probe_->outcomes.size()))
        .value("correct", correct)
        .value("wrong", wrong)
        .value("failed", failed)
        .value("without_query", no_query);
    json.begin_array("outcomes");
    for (const auto& o : probe_->outcomes) {
      json.begin_object()
          .value("x_m", o.truth.x)
          .value("y_m", o.truth.y)
          .value("yaw_rad", o.truth.yaw)
          .value("outcome", !o.relocalised ? "failed"
                            : o.wrong      ? "wrong"
                                           : "correct");
      if (o.relocalised)
        json.value("estimate_x_m", o.estimate.x)
            .value("estimate_y_m", o.estimate.y)
            .value("estimate_yaw_rad", o.estimate.yaw);
      if (!o.note.empty()) json.value("note", o.note);
      json.end_object();
    }
    json.end_array().end_object();
  }

 private:
  std::uint64_t poses_;
  HoldMission hold_;
  std::unique_ptr<RelocalisationProbe> probe_;
};

}  // namespace

std::unique_ptr<Strategy> make_strategy(const Arguments& args) {
  if (args.relocalise_poses > 0) return std::make_unique<RelocaliseStrategy>(args.relocalise_poses);
  if (args.strategy == "navigate") return std::make_unique<NavigateStrategy>();
  if (args.strategy == "route") return std::make_unique<RouteStrategy>();
  if (args.strategy == "fe") return std::make_unique<FeStrategy>();
  return std::make_unique<SaeStrategy>();
}

}  // namespace sae::tools::sae_sim
