// sae-sim: runs the engine on the desktop simulator over one world and writes the map picture,
// the ROS map, both trajectories and summary.json.
#include <sys/resource.h>

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "fsm/fe_mission.hpp"
#include "fsm/route_mission.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/outputs.hpp"
#include "tools/common/route.hpp"
#include "tools/common/scoring.hpp"

namespace {

using namespace sae;

const char* kUsage =
    "usage: sae-sim [--world FILE | --generate SEED] [--seed N] [--drift SCALE] [--duration-s S]\n"
    "               [--strategy fe|route] [--config FILE] [--set KEY=VALUE]... [--out DIR] "
    "[--quiet]\n"
    "       sae-sim --list-settings\n"
    "  --world FILE     ROS map_server YAML or HouseExpo JSON (default: the generated home, seed "
    "1)\n"
    "  --generate SEED  a procedurally generated home\n"
    "  --seed N         run seed: every random source of the simulation derives from it (default "
    "1)\n"
    "  --drift SCALE    multiplies every odometry and gyro noise (0 = perfect, 1 = default)\n"
    "  --duration-s S   simulated time limit (default 1800)\n"
    "  --out DIR        output folder (default out/sim)\n";

struct Arguments {
  std::string world;
  bool generate = false;
  std::uint64_t generate_seed = 1;
  std::uint64_t seed = 1;
  double drift = 1.0;
  double duration_s = 1800.0;
  std::string strategy = "fe";
  std::string config;
  std::vector<std::string> settings;
  std::string out = "out/sim";
  bool quiet = false;
  bool list_settings = false;
};

bool parse_u64(const char* text, std::uint64_t& out) {
  if (!text || !*text || *text == '-') return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(text, &end, 10);
  return *end == '\0' && errno == 0;
}
bool parse_double(const char* text, double& out) {
  if (!text || !*text) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text, &end);
  return *end == '\0' && errno == 0 && std::isfinite(out);
}

Status parse_arguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)what;
      return argv[++i];
    };
    if (flag == "--world") {
      const char* v = need("FILE");
      if (!v) return Status::error("--world needs a file");
      a.world = v;
    } else if (flag == "--generate") {
      if (!parse_u64(need("SEED"), a.generate_seed))
        return Status::error("--generate needs a non-negative whole number");
      a.generate = true;
    } else if (flag == "--seed") {
      if (!parse_u64(need("N"), a.seed))
        return Status::error("--seed needs a non-negative whole number");
    } else if (flag == "--drift") {
      if (!parse_double(need("SCALE"), a.drift) || a.drift < 0.0 || a.drift > 100.0)
        return Status::error("--drift needs a number in [0, 100]");
    } else if (flag == "--duration-s") {
      if (!parse_double(need("S"), a.duration_s) || a.duration_s <= 0.0 || a.duration_s > 1e6)
        return Status::error("--duration-s needs a number of seconds in (0, 1e6]");
    } else if (flag == "--strategy") {
      const char* v = need("NAME");
      if (!v) return Status::error("--strategy needs a name");
      a.strategy = v;
      if (a.strategy != "route" && a.strategy != "fe")
        return Status::error("--strategy '" + a.strategy + "' is unknown (known: fe, route)");
    } else if (flag == "--config") {
      const char* v = need("FILE");
      if (!v) return Status::error("--config needs a file");
      a.config = v;
    } else if (flag == "--set") {
      const char* v = need("KEY=VALUE");
      if (!v || !std::strchr(v, '=')) return Status::error("--set needs KEY=VALUE");
      a.settings.push_back(v);
    } else if (flag == "--out") {
      const char* v = need("DIR");
      if (!v) return Status::error("--out needs a folder");
      a.out = v;
    } else if (flag == "--quiet") {
      a.quiet = true;
    } else if (flag == "--list-settings") {
      a.list_settings = true;
    } else if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else {
      return Status::error("unknown argument '" + flag + "'");
    }
  }
  if (a.generate && !a.world.empty())
    return Status::error("give either --world or --generate, not both");
  return Status::ok();
}

std::uint64_t peak_memory_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024u;
}

class Recorder final : public engine::TickObserver {
 public:
  Recorder(const engine::Engine& engine, const sim::SimBackend& sim, double duration_s, bool quiet)
      : engine_(engine), sim_(sim), duration_s_(duration_s), quiet_(quiet) {
    const auto ticks = static_cast<std::size_t>(duration_s * 10.0) + 16;
    stamps.reserve(ticks);
    believed.reserve(ticks);
    truth.reserve(ticks);
  }
  void after_tick(hal::TimeNs now_ns) override {
    stamps.push_back(now_ns);
    believed.push_back(engine_.pose());
    truth.push_back(sim_.true_pose());
    const double t = hal::to_seconds(now_ns);
    if (!quiet_ && t >= next_report_s_) {
      std::fprintf(stderr,
                   "[sae-sim] t=%6.0f s of at most %.0f s  distance=%6.1f m  keyframes=%zu  "
                   "collisions=%" PRIu64 "\n",
                   t, duration_s_, sim_.distance_travelled_m(), engine_.keyframes().size(),
                   sim_.collisions());
      next_report_s_ += 60.0;
    }
  }
  std::vector<hal::TimeNs> stamps;
  std::vector<Pose2> believed;
  std::vector<Pose2> truth;

 private:
  const engine::Engine& engine_;
  const sim::SimBackend& sim_;
  double duration_s_;
  bool quiet_;
  double next_report_s_ = 0.0;
};

int fail(const Status& s) {
  std::fprintf(stderr, "sae-sim: %s\n", s.message().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  Status s = parse_arguments(argc, argv, args);
  if (!s) {
    std::fprintf(stderr, "sae-sim: %s\n%s", s.message().c_str(), kUsage);
    return 2;
  }
  engine::EngineOptions options;
  if (!args.config.empty()) {
    s = engine::apply_config_file(args.config, options);
    if (!s) return fail(s);
  }
  for (const auto& kv : args.settings) {
    const auto eq = kv.find('=');
    s = engine::apply_config_value(kv.substr(0, eq), kv.substr(eq + 1), options, "--set " + kv);
    if (!s) return fail(s);
  }
  if (args.list_settings) {
    std::fputs(engine::config_keys(options).c_str(), stdout);
    return 0;
  }

  sim::World world;
  std::string world_name;
  if (!args.world.empty()) {
    s = sim::load_world(args.world, world);
    world_name = args.world;
  } else {
    s = sim::generate_home(args.generate_seed, sim::HomeGeneratorOptions{}, world);
    world_name = "generated:" + std::to_string(args.generate_seed);
  }
  if (!s) return fail(s.with_context("world " + (args.world.empty() ? world_name : args.world)));

  sim::SimOptions sim_options;
  sim_options.drift_scale = args.drift;
  sim::SimBackend sim;
  s = sim.init(world, sim_options, args.seed);
  if (!s) return fail(s.with_context("simulator"));

  // The mission: frontier exploration, or a scripted tour of the true world.
  fsm::RouteMission route;
  fsm::FeMission fe;
  fsm::Mission* mission = nullptr;
  std::vector<Point2> tour;
  if (args.strategy == "route") {
    s = route.reserve(fsm::RouteOptions{});
    if (!s) return fail(s);
    tour = tools::scripted_tour(sim.world(), tools::TourOptions{});
    if (tour.size() < 2)
      return fail(Status::error("world " + world_name + ": no route from the start pose"));
    s = route.set_route(tour.data(), tour.size());
    if (!s) return fail(s);
    mission = &route;
  } else {
    algos::OccupancyGrid geometry;  // start-up only: the snapshot geometry the planners size for
    s = geometry.reserve(options.map);
    if (!s) return fail(s.with_context("engine configuration"));
    fsm::FeMissionOptions fe_options;
    fe_options.explorer.costmap.footprint_radius_m = sim_options.robot.footprint_radius_m;
    fe_options.max_exploration_s = args.duration_s;
    s = fe.reserve(fe_options, geometry);
    if (!s) return fail(s.with_context("fe mission"));
    mission = &fe;
  }

  engine::Engine engine(sim.hal(), *mission);
  s = engine.configure(options);
  if (!s) return fail(s.with_context("engine configuration"));

  std::error_code ec;
  std::filesystem::create_directories(args.out, ec);
  if (ec) return fail(Status::error(args.out + ": cannot create output folder: " + ec.message()));

  if (!args.quiet)
    std::fprintf(stderr,
                 "[sae-sim] world %s (%.0f m2 free), seed %" PRIu64 ", drift %.2f, strategy %s\n",
                 world_name.c_str(), sim.world().free_area_m2(), args.seed, args.drift,
                 args.strategy.c_str());
  Recorder recorder(engine, sim, args.duration_s, args.quiet);
  engine.start();
  engine.run(args.duration_s, &recorder);

  const tools::ExplorableArea area = tools::explorable_area(sim.world(), tools::CoverageOptions{});
  const double coverage = tools::coverage(sim.world(), area, engine.map());
  const double accuracy = tools::map_accuracy(sim.world(), engine.map(), 2);
  const double ate = tools::ate_rmse_m(recorder.believed, recorder.truth, sim.true_start_pose());

  const std::string dir = args.out + "/";
  tools::MapOverlay overlay;
  for (std::size_t i = 0; i < engine.keyframes().size(); ++i)
    overlay.keyframes.push_back(engine.keyframes()[i].pose.position());
  for (const auto& p : tour) overlay.planned_path.push_back(p);
  if (args.strategy == "fe") {
    const auto& detector = fe.explorer().detector();
    for (std::size_t f = 0; f < detector.frontier_count(); ++f)
      for (std::size_t k = 0; k < detector.frontier(f).cell_count; ++k)
        overlay.frontier_cells.push_back(
            engine.map().center_of(detector.frontier_cell(detector.frontier(f), k)));
    for (const auto& v : fe.explorer().viewpoints().viewpoints())
      if (v.status == algos::ViewpointStatus::valid) overlay.viewpoints.push_back(v.pose);
    overlay.has_goal = fe.has_goal();
    overlay.goal = fe.goal().pose;
    for (const auto& p : engine.active_plan().path) overlay.planned_path.push_back(p);
  }
  for (const Status& w :
       {tools::write_map_png(dir + "map.png", engine.map(), recorder.believed, sim.world(),
                             recorder.truth, overlay),
        tools::write_ros_map(engine.map(), dir + "map.pgm", dir + "map.yaml"),
        tools::write_tum(dir + "trajectory.tum", recorder.stamps, recorder.believed)}) {
    if (!w) return fail(w);
  }
  // The true trajectory in the map frame (the true start pose), so both files compare directly.
  std::vector<Pose2> truth_map;
  truth_map.reserve(recorder.truth.size());
  for (const auto& p : recorder.truth)
    truth_map.push_back(sim.true_start_pose().inverse().compose(p));
  s = tools::write_tum(dir + "trajectory_gt.tum", recorder.stamps, truth_map);
  if (!s) return fail(s);

  const auto host = engine.statistics().host_ms();
  const auto work = engine.statistics().work_units();
  char hash[32];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, engine.output_hash());
  bool succeeded = engine.mission().state() == fsm::MissionState::succeeded;
  std::string termination =
      engine.mission().termination()[0] ? engine.mission().termination() : "time limit";
  if (args.strategy == "fe") {
    const std::string end = fe.exploration_end();
    succeeded = succeeded && end.rfind("exploration complete", 0) == 0;
    termination =
        (end.empty() ? std::string("time limit during exploration") : end) + "; " + termination;
  }
  const Pose2 home_error = sim.true_start_pose().between(sim.true_pose());
  tools::JsonWriter json;
  json.begin_object()
      .value("world", world_name)
      .value("seed", args.seed)
      .value("strategy", args.strategy)
      .value("drift", args.drift)
      .value("success", succeeded)
      .value("termination", termination)
      .value("sim_time_s", hal::to_seconds(sim.now_ns()))
      .value("ticks", static_cast<std::uint64_t>(engine.statistics().ticks()))
      .value("distance_m", sim.distance_travelled_m())
      .value("explorable_area_m2", area.area_m2)
      .value("coverage", coverage)
      .value("map_accuracy", accuracy)
      .value("ate_rmse_m", ate)
      .value("collisions", sim.collisions())
      .value("path_length_m", sim.distance_travelled_m())
      .value("return_home_error_m", std::hypot(home_error.x, home_error.y))
      .value("return_home_yaw_error_rad", std::fabs(home_error.yaw))
      .value("keyframes", static_cast<std::uint64_t>(engine.keyframes().size()))
      .value("loop_closures", engine.slam().loop_closures())
      .value("map_rebuilds", engine.slam().rebuilds());
  if (args.strategy == "fe") {
    const auto& st = fe.statistics();
    json.value("exploration_time_s", st.exploration_time_s)
        .value("goals", st.goals)
        .value("goal_switches", st.goal_switches)
        .value("goals_reached", st.goals_reached)
        .value("goals_failed", st.goals_failed)
        .value("blacklisted", st.blacklisted)
        .value("evaluations", st.evaluations);
  }
  json.begin_object("tick_compute_ms")
      .value("median", host.median)
      .value("p99", host.p99)
      .value("max", host.max)
      .end_object()
      .begin_object("tick_work_units")
      .value("median", work.median)
      .value("p99", work.p99)
      .value("max", work.max)
      .end_object()
      .value("tick_overruns", engine.statistics().overruns())
      .value("memory_reserved_bytes", static_cast<std::uint64_t>(engine.budget().total_bytes()))
      .value("memory_budget_bytes", static_cast<std::uint64_t>(engine.budget().budget_bytes()))
      .value("peak_memory_bytes", peak_memory_bytes())
      .value("output_hash", std::string(hash))
      .end_object();
  s = json.write(dir + "summary.json");
  if (!s) return fail(s);
  if (!args.quiet) std::fputs(json.text().c_str(), stdout);
  return 0;
}
