// sae-run: the device program. Runs the engine on the QCS605 backend (the devices named by a
// board file), stops the base safely on SIGINT / SIGTERM, prints a status line, and writes the
// map, the believed trajectory and summary.json. `--probe` lists the board's devices and what is
// missing. Links no OpenCV: it cross-builds with the engine.
#include <signal.h>

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "hal/support/number_text.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/qcs605/board.hpp"
#include "platform/qcs605/kernel.hpp"
#include "platform/qcs605/realtime.hpp"
#include "platform/replay/recording_hal.hpp"
#include "tools/common/command_line.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/preflight.hpp"
#include "tools/common/run_files.hpp"
#include "tools/common/settings.hpp"
#include "tools/sae-run/device_kernel.hpp"
#include "tools/sae-run/device_log.hpp"

namespace {

using namespace sae;

const char* kUsage =
    "usage: sae-run --board FILE [--config FILE] [--set KEY=VALUE]... [--strategy sae|fe]\n"
    "               [--duration-s S] [--out DIR] [--record FILE] [--quiet]\n"
    "       sae-run --board FILE --probe\n"
    "       sae-run --list-settings | --list-board-keys\n"
    "  --board FILE     the board file: device paths, mounts, calibration, limits\n"
    "  --probe          open every device of the board, list each with what is missing or\n"
    "                   wrong; exit 0 only when all are there\n"
    "  --config FILE    engine settings, key = value lines; --set sets one (sae.* keys: the\n"
    "                   SAE mission)\n"
    "  --duration-s S   time limit (default 7200)\n"
    "  --out DIR        output folder (default out/run)\n"
    "  --record FILE    write every HAL read and each tick's end to a replay log, to replay\n"
    "                   on a desk with sae-replay\n"
    "  --version        the version and the source tree it was built from\n"
    "SIGINT / SIGTERM stop the engine and send the base a zero command.\n"
    "Exit status: 0 the run ended (mission end, time limit, SIGINT / SIGTERM) and its outputs\n"
    "are written; 1 --probe found a device missing or wrong; 2 bad arguments, board file or\n"
    "settings (the message names the file and line or key); 3 a device that fails to open or\n"
    "start, or an output or recording that cannot be written.\n";

struct Arguments {
  std::string board;
  std::string config;
  std::vector<std::string> settings;
  std::string strategy = "sae";
  double duration_s = 7200.0;
  std::string out = "out/run";
  std::string record;
  bool probe = false;
  bool quiet = false;
  bool list_settings = false;
  bool list_board_keys = false;
};

const tools::NameFlag<Arguments> kNameFlags[] = {
    {"--board", "a file", &Arguments::board},
    {"--config", "a file", &Arguments::config},
    {"--out", "a folder", &Arguments::out},
    {"--record", "a file", &Arguments::record},
};
const tools::SwitchFlag<Arguments> kSwitches[] = {
    {"--probe", &Arguments::probe},
    {"--quiet", &Arguments::quiet},
    {"--list-settings", &Arguments::list_settings},
    {"--list-board-keys", &Arguments::list_board_keys},
};

Status parse_arguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    std::string value;
    const auto take = [&](const char* what) {
      return tools::take_flag_value(argc, argv, i, what, value);
    };
    Status s;
    if (const auto* named = tools::find_flag(kNameFlags, flag)) {
      if ((s = take(named->what))) a.*named->field = value;
    } else if (const auto* on = tools::find_flag(kSwitches, flag)) {
      a.*on->field = true;
    } else if (flag == "--set") {
      if ((s = take("KEY=VALUE"))) {
        if (value.find('=') == std::string::npos) return Status::error("--set needs KEY=VALUE");
        a.settings.push_back(value);
      }
    } else if (flag == "--strategy") {
      if ((s = take("a name"))) {
        a.strategy = value;
        if (a.strategy != "sae" && a.strategy != "fe")
          return Status::error("--strategy '" + a.strategy + "' is unknown (known: sae, fe)");
      }
    } else if (flag == "--duration-s") {
      if ((s = take("seconds"))) {
        if (!parse_real(value, a.duration_s) || !(a.duration_s > 0.0) || a.duration_s > 1e6)
          return Status::error("--duration-s needs a number of seconds in (0, 1e6]");
      }
    } else {
      return tools::answer_common_flag(flag, "sae-run", kUsage);
    }
    if (!s) return s;
  }
  if (a.board.empty() && !a.list_settings && !a.list_board_keys)
    return Status::error("--board FILE is required");
  return Status::ok();
}

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int signal_number) { g_stop_signal = signal_number; }

Status install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a sleep is interrupted, the clock resumes it
  for (const int signal_number : {SIGINT, SIGTERM})
    if (sigaction(signal_number, &action, nullptr) != 0)
      return Status::error(std::string("cannot install the handler of ") +
                           strsignal(signal_number) + ": " + std::strerror(errno));
  return Status::ok();
}

int fail(const Status& s) {
  std::fprintf(stderr, "sae-run: %s\n", s.message().c_str());
  return tools::kExitBadInput;
}
// A device, the real-time set-up or an output failed.
int fail_run(const Status& s) {
  fail(s);
  return tools::kExitRunError;
}

// Records the believed trajectory (reserved before the run: the tick loop allocates nothing),
// stops the engine when a stop signal came, prints the status line.
class RunObserver final : public engine::TickObserver {
 public:
  RunObserver(engine::Engine& engine, qcs605::Qcs605Backend& backend, double duration_s, bool quiet)
      : engine_(engine), backend_(backend), quiet_(quiet) {
    const auto ticks = static_cast<std::size_t>(duration_s * 10.0) + 16;
    stamps.reserve(ticks);
    poses.reserve(ticks);
  }
  void after_tick(hal::TimeNs now_ns) override {
    if (start_ns_ < 0) start_ns_ = now_ns;
    if (stamps.size() < stamps.capacity()) {
      stamps.push_back(now_ns);
      poses.push_back(engine_.pose());
    }
    if (g_stop_signal != 0 && engine_.state() != engine::EngineState::stopped) {
      stopped_by_signal = g_stop_signal;
      engine_.stop();
    }
    const double t = hal::to_seconds(now_ns - start_ns_);
    if (!quiet_ && t >= next_status_s_) {
      print_status(t);
      next_status_s_ += 10.0;
    }
  }
  void print_status(double t) const {
    const qcs605::FrameSourceCounters& depth = backend_.depth_counters();
    const qcs605::StereoCounters& stereo = backend_.stereo_counters();
    const qcs605::SerialBaseCounters& base = backend_.drive().counters();
    std::fprintf(stderr,
                 "[sae-run] t=%6.0f s  %s  distance=%6.1f m  keyframes=%zu  depth %" PRIu64
                 " (dropped %" PRIu64 ")  stereo %" PRIu64 " (skew %" PRIu64
                 ")  imu dropped %" PRIu64 "  base silences %" PRIu64 "\n",
                 t, engine::to_string(engine_.state()), engine_.distance_m(),
                 engine_.keyframes().size(), depth.delivered, depth.dropped, stereo.pairs,
                 stereo.skew_rejected, backend_.imu().counters().dropped_overflow, base.silences);
  }
  std::vector<hal::TimeNs> stamps;
  std::vector<Pose2> poses;
  int stopped_by_signal = 0;

 private:
  engine::Engine& engine_;
  qcs605::Qcs605Backend& backend_;
  bool quiet_;
  hal::TimeNs start_ns_ = -1;
  double next_status_s_ = 0.0;
};

int probe(qcs605::Qcs605Backend& backend, const qcs605::BoardConfig& board) {
  const Status s = backend.open(board);
  std::printf("board %s\n", board.name.empty() ? "(unnamed)" : board.name.c_str());
  int missing = 0;
  for (const qcs605::DeviceReport& r : backend.devices()) {
    std::printf("  %-12s %-8s %s\n", r.device.c_str(), r.status ? "ok" : "MISSING",
                r.where.c_str());
    if (!r.status) {
      std::printf("               %s\n", r.status.message().c_str());
      ++missing;
    }
  }
  backend.close();
  if (s && missing == 0) {
    std::printf("all %zu devices present\n", backend.devices().size());
    return 0;
  }
  if (missing == 0) std::printf("%s\n", s.message().c_str());
  std::printf("%d of %zu devices missing or wrong\n", missing, backend.devices().size());
  return tools::kExitFailed;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  Status s = parse_arguments(argc, argv, args);
  if (!s) return tools::refuse_command_line("sae-run", s, kUsage);
  engine::EngineOptions options;
  fsm::MissionOptions mission_options;
  if (const std::optional<int> exit_status = tools::settle_run_settings(
          "sae-run", args.config, args.settings, args.list_settings, options, mission_options))
    return *exit_status;
  qcs605::BoardConfig board;
  if (args.list_board_keys) {
    std::fputs(qcs605::board_keys(board).c_str(), stdout);
    return 0;
  }
  s = qcs605::load_board_file(args.board, board);
  if (!s) return fail(s);

  const std::unique_ptr<qcs605::Kernel> device_kernel = tools::make_device_kernel(board);
  qcs605::Kernel& kernel = *device_kernel;
  qcs605::Qcs605Backend backend(kernel);
  if (args.probe) return probe(backend, board);

  // The output folder before the devices: a run's outputs are never lost to an error found late.
  s = tools::prepare_output_folder(args.out, "--out");
  if (s && !args.record.empty()) s = tools::check_output_file(args.record, "--record");
  if (!s) return fail_run(s);
  s = install_stop_handlers();
  if (!s) return fail_run(s);
  s = backend.open(board);
  if (!s) return fail_run(s);

  // The mission, sized for the engine's map (start-up only).
  fsm::SaeMission sae_mission;
  fsm::FeMission fe_mission;
  fsm::Mission* mission = nullptr;
  s = tools::reserve_exploration_mission(args.strategy, options.map, mission_options,
                                         board.base.limits.footprint_radius_m, args.duration_s,
                                         sae_mission, fe_mission, mission);
  if (!s) return fail(s);
  // --record: every HAL call goes through the recorder's ring (in the engine's memory budget).
  std::unique_ptr<replay::RecordingHal> recording;
  if (!args.record.empty()) {
    recording = std::make_unique<replay::RecordingHal>(backend.hal());
    s = recording->reserve(tools::device_recording_options(board));
    if (!s) return fail(s.with_context("--record"));
  }
  engine::Engine engine(recording ? recording->hal() : backend.hal(), *mission);
  if (recording)
    engine.add_external_reservation("recording ring", recording->ring().capacity_bytes());
  s = engine.configure(options);
  if (!s) return fail(s.with_context("engine configuration"));
  if (recording) {
    s = recording->open(args.record,
                        tools::device_log_metadata(options, args.strategy, mission_options, board,
                                                   args.duration_s));
    if (!s) return fail_run(s.with_context("--record"));
  }

  // Every reservation is made: lock the memory, pre-fault the stack, go real-time.
  qcs605::RealtimeReport realtime;
  s = qcs605::apply_realtime(kernel, board.realtime, realtime);
  if (!args.quiet) std::fprintf(stderr, "[sae-run] real-time set-up:\n%s", realtime.text().c_str());
  if (!s) return fail_run(s);

  RunObserver observer(engine, backend, args.duration_s, args.quiet);
  if (!args.quiet)
    std::fprintf(stderr, "[sae-run] board %s, strategy %s, at most %.0f s\n", board.name.c_str(),
                 args.strategy.c_str(), args.duration_s);
  engine.start();
  Status recorded;
  if (recording) {
    replay::RecordingObserver recording_observer(*recording, engine, &observer);
    engine.run(args.duration_s, &recording_observer);
    recorded = recording_observer.status;
    if (recorded) recorded = recording->close();
  } else {
    engine.run(args.duration_s, &observer);
  }
  // The engine's last command and the backend's zero command both stop the wheels; the MCU's
  // time to live would stop them anyway.
  backend.close();
  if (!args.quiet)
    observer.print_status(observer.stamps.empty()
                              ? 0.0
                              : hal::to_seconds(observer.stamps.back() - observer.stamps.front()));

  const char* termination = observer.stopped_by_signal != 0 ? strsignal(observer.stopped_by_signal)
                            : engine.mission().termination()[0] ? engine.mission().termination()
                                                                : "time limit";
  s = tools::write_ros_map(engine.map(), args.out + "/map.pgm", args.out + "/map.yaml");
  if (s) s = tools::write_tum(args.out + "/trajectory.tum", observer.stamps, observer.poses);
  if (!s) return fail_run(s);
  const qcs605::FrameSourceCounters& depth = backend.depth_counters();
  const qcs605::StereoCounters& stereo = backend.stereo_counters();
  const qcs605::SerialBaseCounters& base = backend.drive().counters();
  tools::JsonWriter json;
  json.begin_object()
      .value("board", board.name)
      .value("strategy", args.strategy)
      .value("termination", termination)
      .value("success", engine.mission().state() == fsm::MissionState::succeeded)
      .value("ticks", static_cast<std::uint64_t>(observer.stamps.size()))
      .value("distance_m", engine.distance_m())
      .value("keyframes", static_cast<std::uint64_t>(engine.keyframes().size()))
      .value("output_hash", engine.output_hash())
      .begin_object("devices")
      .value("depth_frames", depth.delivered)
      .value("depth_dropped", depth.dropped)
      .value("depth_error_frames", depth.error_frames)
      .value("stereo_pairs", stereo.pairs)
      .value("stereo_skew_rejected", stereo.skew_rejected)
      .value("stereo_worst_skew_s", hal::to_seconds(stereo.worst_skew_ns))
      .value("imu_samples", backend.imu().counters().samples)
      .value("imu_dropped", backend.imu().counters().dropped_overflow)
      .value("base_commands", base.commands_sent)
      .value("base_silences", base.silences)
      .value("base_watchdog_stops", base.watchdog_stops)
      .value("base_crc_errors", backend.drive().link_counters().crc_errors)
      .value("clock_interrupted_sleeps", backend.clock().interrupted_sleeps())
      .end_object();
  // On the device the HAL read time is the drivers' own (dequeues, serial reads), apart from the
  // engine's compute per stage.
  tools::write_tick_statistics(json, engine.statistics());
  json.value("tick_overruns", engine.statistics().overruns()).begin_object("realtime");
  for (const qcs605::RealtimeStepResult& step : realtime.steps)
    json.value(step.step, step.tried ? (step.succeeded ? "ok" : step.detail) : "not tried");
  json.end_object().end_object();
  s = json.write(args.out + "/summary.json");
  if (!s) return fail_run(s);
  // A failed recording fails the run, after the run's own outputs are written.
  if (!recorded) return fail_run(recorded.with_context("--record"));
  return tools::kExitOk;
}
