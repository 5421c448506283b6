// sae-eval: runs worlds x seeds x drift levels x strategies through sae-sim in parallel processes,
// one results.jsonl line per episode (resumable, shardable), then writes summary.json, report.md
// and the plots. The episodes themselves are deterministic; only this scheduler looks at the wall
// clock (progress, the per-episode time limit), and nothing it measures enters a result.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hal/support/input_file.hpp"
#include "hal/support/number_text.hpp"
#include "platform/sim/fault_model.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/command_line.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/map_origin.hpp"
#include "tools/common/preflight.hpp"
#include "tools/common/settings.hpp"
#include "tools/common/version.hpp"
#include "tools/sae-eval/episodes.hpp"
#include "tools/sae-eval/fault_sweep.hpp"
#include "tools/sae-eval/report.hpp"

using namespace sae;
using namespace sae::tools::eval;

namespace {

const char* const kUsage =
    "usage: sae-eval [--worlds DIR]... [--generate COUNT] [--seeds K] [--drift SCALE[,SCALE...]]\n"
    "                [--strategies fe,sae] [--duration-s S] [--episode-timeout-s S] [-j N]\n"
    "                [--shard I/N] [--sim PATH] [--config FILE] [--set KEY=VALUE]...\n"
    "                [--navigation-poses N]\n"
    "                [--relocalisation-poses N] [--retry-errors] [--faults FILE] --out DIR\n"
    "       sae-eval --merge --out DIR SHARD_DIR...   combine shards' results, then report\n"
    "       sae-eval --report --out DIR               report again from DIR/results.jsonl\n"
    "  --worlds DIR        every map under DIR (ROS map_server *.yaml, HouseExpo *.json)\n"
    "  --generate COUNT    generated homes 1..COUNT as well\n"
    "  --seeds K           run seeds 1..K per world (default 1)\n"
    "  --drift LIST        odometry drift levels; several make a drift sweep (default 1)\n"
    "  --strategies LIST   default fe,sae\n"
    "  --duration-s S      simulated time limit per episode (default 7200)\n"
    "  --episode-timeout-s host seconds before a hung episode is killed (default 1800)\n"
    "  -j N                episodes at once (default 2)\n"
    "  --shard I/N         run only world-seed-drift runs I, I+N, I+2N, ... (0 <= I < N), each\n"
    "                      with all its strategies, for job arrays\n"
    "  --sim PATH          the sae-sim program (default: beside this program)\n"
    "  --config FILE       a settings file (sae-sim --config: key = value lines) passed to\n"
    "                      every sae-sim run; checked before any runs, its contents part of the\n"
    "                      run's identity (tools/sae-eval/configs/halls.conf: industrial halls)\n"
    "  --set KEY=VALUE     passed to every sae-sim run (after --config)\n"
    "  --navigation-poses N  after each exploration, load its saved map in a new run and\n"
    "                      drive the world's N fixed poses in order, then home (sae-sim\n"
    "                      --strategy navigate; default 50; 0: off); navigation success\n"
    "                      (>= 90 % of goals reached, home within 0.5 m) is reported beside\n"
    "                      the map rule, with relocalisations along the route per strategy\n"
    "  --relocalisation-poses N  after each exploration, load its saved map in a new run and\n"
    "                      set the robot down at the world's N fixed poses, one relocalisation\n"
    "                      each (the older test; default 0: off)\n"
    "  --retry-errors      run again episodes recorded as errors (default: keep them)\n"
    "  --faults FILE       the set once without faults (DIR/none/) and once with each fault line\n"
    "                      of FILE (\"NAME KEY=VALUE...\", DIR/NAME/; tools/sae-eval/faults.txt),\n"
    "                      then DIR/faults.md: success with and without each fault; with\n"
    "                      --report, only the table again\n"
    "  --version           the version and the source tree it was built from\n"
    "Exit status: 0 every episode ran (failed missions included), 1 some episodes are errors\n"
    "(crashed, hung, refused by sae-sim; listed in the report), 2 refused before any episode:\n"
    "bad arguments, a --worlds folder or map that does not load, a bad --set, results or shards\n"
    "made by another build or with other settings; 3 the output folder cannot be written;\n"
    "130 / 143 interrupted (the finished episodes are recorded).\n";

struct Arguments {
  std::vector<std::string> world_dirs;
  std::uint64_t generate = 0;
  std::uint64_t seeds = 1;
  std::vector<double> drifts{1.0};
  std::vector<std::string> strategies{"fe", "sae"};
  double duration_s = 7200.0;
  double episode_timeout_s = 1800.0;
  std::size_t jobs = 2;
  std::size_t shard_index = 0, shard_count = 1;
  std::string sim;
  std::string config;  // --config FILE
  std::vector<std::string> settings;
  bool retry_errors = false;
  std::string faults;  // --faults FILE
  std::size_t relocalise_poses = 0;
  std::size_t navigate_poses = 50;
  bool merge = false;
  bool report_only = false;
  std::vector<std::string> merge_dirs;
  std::string out;
  RunIdentity identity;  // of this run's episodes: the build and the settings
};

// Legal but absurd sets are refused before anything runs: an episode takes minutes of one core,
// so 100 000 of them is months of this machine, and the episode list itself (about 200 bytes an
// episode) would not fit in memory long before the product of the counts stops growing.
constexpr std::uint64_t kMaxGeneratedHomes = 100000;
constexpr std::uint64_t kMaxSeeds = 100000;
constexpr double kMaxEpisodes = 100000.0;

bool parse_u64(const std::string& text, std::uint64_t& out) {
  std::size_t v = 0;
  if (!parse_count(text, v)) return false;
  out = v;
  return true;
}
bool parse_double(const std::string& text, double& out) { return parse_real(text, out); }
std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(text);
  // Blanks around an item are not part of it ("--drift '0, 1'").
  while (std::getline(in, item, sep)) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? std::string() : item.substr(b, e - b + 1));
  }
  return out;
}

Status parse_arguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto need = [&]() -> std::string { return i + 1 < argc ? argv[++i] : std::string(); };
    auto missing = [&](const char* what) { return Status::error(flag + " needs " + what); };
    if (flag == "--worlds") {
      const std::string v = need();
      if (v.empty()) return missing("a folder");
      a.world_dirs.push_back(v);
    } else if (flag == "--generate") {
      const std::string v = need();
      if (!parse_u64(v, a.generate))
        return Status::error("--generate '" + v + "': not a count of homes (a whole number)");
      if (a.generate > kMaxGeneratedHomes)
        return Status::error("--generate " + v + ": more than the " +
                             std::to_string(kMaxGeneratedHomes) + " homes a set may have");
    } else if (flag == "--seeds") {
      const std::string v = need();
      if (!parse_u64(v, a.seeds) || a.seeds < 1)
        return Status::error("--seeds '" + v + "': not a seed count (a whole number >= 1)");
      if (a.seeds > kMaxSeeds)
        return Status::error("--seeds " + v + ": more than the " + std::to_string(kMaxSeeds) +
                             " run seeds a set may have");
    } else if (flag == "--drift") {
      const std::string v = need();
      a.drifts.clear();
      for (const std::string& item : split(v, ',')) {
        double d = 0.0;
        if (!parse_double(item, d) || d < 0.0 || d > 100.0)
          return Status::error("--drift: '" + item + "' is not a drift scale in [0, 100]");
        a.drifts.push_back(d);
      }
      if (a.drifts.empty()) return missing("at least one drift scale");
    } else if (flag == "--strategies") {
      a.strategies = split(need(), ',');
      if (a.strategies.empty()) return missing("at least one strategy");
      for (const std::string& s : a.strategies)
        if (s != "fe" && s != "sae" && s != "route")
          return Status::error("--strategies: unknown strategy '" + s + "' (fe, sae, route)");
    } else if (flag == "--duration-s") {
      if (!parse_double(need(), a.duration_s) || a.duration_s <= 0.0 || a.duration_s > 1e6)
        return missing("a duration in (0, 1e6] s");
    } else if (flag == "--episode-timeout-s") {
      if (!parse_double(need(), a.episode_timeout_s) || a.episode_timeout_s <= 0.0)
        return missing("a positive number of seconds");
    } else if (flag == "-j") {
      std::uint64_t j = 0;
      if (!parse_u64(need(), j) || j < 1 || j > 256) return missing("a job count in [1, 256]");
      a.jobs = static_cast<std::size_t>(j);
    } else if (flag == "--shard") {
      const std::vector<std::string> parts = split(need(), '/');
      std::uint64_t index = 0, count = 0;
      if (parts.size() != 2 || !parse_u64(parts[0], index) || !parse_u64(parts[1], count) ||
          count < 1 || index >= count)
        return missing("I/N with 0 <= I < N");
      a.shard_index = static_cast<std::size_t>(index);
      a.shard_count = static_cast<std::size_t>(count);
    } else if (flag == "--sim") {
      a.sim = need();
      if (a.sim.empty()) return missing("a program path");
    } else if (flag == "--config") {
      a.config = need();
      if (a.config.empty()) return missing("a settings file");
    } else if (flag == "--set") {
      const std::string v = need();
      if (v.find('=') == std::string::npos) return missing("KEY=VALUE");
      a.settings.push_back(v);
    } else if (flag == "--relocalisation-poses") {
      std::uint64_t n = 0;
      if (!parse_u64(need(), n) || n > 10000) return missing("a pose count in [0, 10000]");
      a.relocalise_poses = static_cast<std::size_t>(n);
    } else if (flag == "--faults") {
      a.faults = need();
      if (a.faults.empty()) return missing("a fault file");
    } else if (flag == "--navigation-poses") {
      std::uint64_t n = 0;
      if (!parse_u64(need(), n) || n > 1000) return missing("a pose count in [0, 1000]");
      a.navigate_poses = static_cast<std::size_t>(n);
    } else if (flag == "--retry-errors") {
      a.retry_errors = true;
    } else if (flag == "--merge") {
      a.merge = true;
    } else if (flag == "--report") {
      a.report_only = true;
    } else if (flag == "--out") {
      a.out = need();
      if (a.out.empty()) return missing("a folder");
    } else if (a.merge && !flag.empty() && flag[0] != '-') {
      a.merge_dirs.push_back(flag);
    } else {
      return tools::answer_common_flag(flag, "sae-eval", kUsage);
    }
  }
  if (a.out.empty()) return Status::error("--out DIR is required");
  if (a.merge && a.merge_dirs.empty()) return Status::error("--merge needs shard folders");
  return Status::ok();
}

std::string self_dir(const char* argv0) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe", ec);
  if (!ec) return self.parent_path().string();
  return std::filesystem::path(argv0).parent_path().string();
}

std::string safe_name(const std::string& key) {
  std::string out;
  for (const char c : key)
    out +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') ? c : '_';
  return out;
}

std::string last_line_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Appends one record and makes it durable before the next episode is reported, so an
// interrupted run loses at most the episodes still running.
class ResultsFile {
 public:
  Status open(const std::string& path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd_ < 0)
      return Status::error(path + ": cannot open for appending (" + std::strerror(errno) + ")");
    path_ = path;
    // A run cut off mid-line leaves a fragment: start the next record on a line of its own.
    struct stat st {};
    if (::fstat(fd_, &st) == 0 && st.st_size > 0) {
      const int rd = ::open(path.c_str(), O_RDONLY);
      char last = '\n';
      if (rd >= 0) {
        if (::pread(rd, &last, 1, st.st_size - 1) != 1) last = '\n';
        ::close(rd);
      }
      if (last != '\n') return append_raw("\n");
    }
    return Status::ok();
  }
  Status append(const std::string& line) { return append_raw(line + "\n"); }
  ~ResultsFile() {
    if (fd_ >= 0) ::close(fd_);
  }

 private:
  Status append_raw(const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return Status::error(path_ + ": write failed (" + std::strerror(errno) + ")");
      done += static_cast<std::size_t>(n);
    }
    ::fsync(fd_);
    return Status::ok();
  }
  int fd_ = -1;
  std::string path_;
};

struct Running {
  pid_t pid = -1;
  Episode episode;
  std::string dir;
  std::chrono::steady_clock::time_point start;
  bool killed = false;
  bool interrupted = false;  // killed because the run was interrupted: not recorded
  EpisodeInputs inputs;      // as the episode started
};

volatile sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

pid_t launch(const Arguments& a, const Episode& e, const std::string& dir) {
  std::vector<std::string> args = {a.sim};
  if (e.world.path.empty()) {
    args.insert(args.end(), {"--generate", std::to_string(e.world.generate_seed)});
  } else {
    args.insert(args.end(), {"--world", e.world.path});
  }
  char drift[32], duration[32];
  std::snprintf(drift, sizeof drift, "%g", e.drift);
  // A navigation needs time for its route whatever the exploration limit is (about 60 s a pose
  // on the default world): 120 s a pose and 300 s more.
  const double duration_s =
      is_navigation(e.strategy)
          ? std::max(a.duration_s, 300.0 + 120.0 * static_cast<double>(e.navigate_poses))
          : a.duration_s;
  std::snprintf(duration, sizeof duration, "%g", duration_s);
  // A relocalisation test is another run of the same world: other sensor noise than the run
  // that made the map.
  const bool relocalisation = is_relocalisation(e.strategy);
  const std::uint64_t run_seed = is_map_test(e.strategy) ? e.seed + 1000 : e.seed;
  args.insert(args.end(), {"--seed", std::to_string(run_seed), "--drift", drift, "--duration-s",
                           duration, "--out", dir, "--quiet"});
  const bool navigation = is_navigation(e.strategy);
  if (relocalisation) {
    args.insert(args.end(), {"--load-map", e.load_map, "--relocalise-poses",
                             std::to_string(e.relocalise_poses)});
  } else if (navigation) {
    args.insert(args.end(), {"--strategy", "navigate", "--load-map", e.load_map, "--navigate-poses",
                             std::to_string(e.navigate_poses)});
  } else {
    args.insert(args.end(), {"--strategy", e.strategy});
    if (a.relocalise_poses > 0 || a.navigate_poses > 0)
      args.insert(args.end(), {"--save-map", dir + "/map.saemap"});
  }
  if (!a.config.empty()) args.insert(args.end(), {"--config", a.config});
  for (const std::string& s : a.settings) args.insert(args.end(), {"--set", s});
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // Child: its own process group (so a kill reaches anything it starts), output to log.txt.
  ::setpgid(0, 0);
  const int log = ::open((dir + "/log.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (log >= 0) {
    ::dup2(log, 1);
    ::dup2(log, 2);
    ::close(log);
  }
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  ::execv(a.sim.c_str(), argv.data());
  std::fprintf(stderr, "cannot start %s: %s\n", a.sim.c_str(), std::strerror(errno));
  std::_Exit(127);
}

// The settings every episode will get, applied and validated as sae-sim applies them.
Status check_run_inputs(const Arguments& a) {
  engine::EngineOptions options;
  fsm::MissionOptions mission_options;
  sim::FaultOptions fault_options;  // sae-sim's own sim.faults.* keys
  tools::ToolSettings faults;
  faults.declare = [&fault_options](SettingsScope root) {
    fault_options.declare_settings(root.scope("sim").scope("faults"));
  };
  faults.validate = [&fault_options] { return fault_options.validate(); };
  return tools::apply_run_settings(a.config, a.settings, options, mission_options, faults);
}

// What the run's identity records of its settings: the --config file's contents (by hash, so a
// changed file is refused at resume and merge, whatever its path) and the --set lines.
std::vector<std::string> identity_settings_list(const Arguments& a) {
  std::vector<std::string> out;
  if (!a.config.empty()) out.push_back("config#" + file_hash(a.config));
  out.insert(out.end(), a.settings.begin(), a.settings.end());
  return out;
}

std::string world_hash_text(const sim::World& world) {
  char text[24];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(tools::world_hash(world)));
  return text;
}

// Every map of the set loads (generated homes are made by sae-sim itself); `hashes` gets each
// map file's raster hash (EpisodeInputs).
Status check_worlds_load(const std::vector<WorldSpec>& worlds,
                         std::map<std::string, std::string>& hashes) {
  for (const WorldSpec& w : worlds) {
    if (w.path.empty()) continue;
    sim::World world;
    const Status s = sim::load_world(w.path, world);
    if (!s) return s.with_context("--worlds: world " + w.name);
    hashes[w.path] = world_hash_text(world);
  }
  return Status::ok();
}

// A resume refuses records whose world file or saved map changed since they were made.
Status check_recorded_inputs(const std::vector<EpisodeResult>& previous,
                             std::map<std::string, std::string> world_hashes,
                             const std::string& results_path) {
  std::map<std::string, std::string> map_hashes;
  for (const EpisodeResult& r : previous) {
    std::string world_now, map_now;
    if (!r.inputs.world_file.empty()) {
      const auto found = world_hashes.find(r.inputs.world_file);
      if (found != world_hashes.end()) {
        world_now = found->second;
      } else {  // a world no longer in the set: its records are still in the aggregate
        sim::World world;
        if (sim::load_world(r.inputs.world_file, world)) world_now = world_hash_text(world);
        world_hashes[r.inputs.world_file] = world_now;
      }
    }
    if (!r.inputs.map_file.empty()) {
      const auto found = map_hashes.find(r.inputs.map_file);
      map_now = found != map_hashes.end() ? found->second : file_hash(r.inputs.map_file);
      map_hashes[r.inputs.map_file] = map_now;
    }
    const Status s = check_inputs(r.inputs, world_now, map_now, r.key(),
                                  results_path + " line " + std::to_string(r.line));
    if (!s) return s;
  }
  return Status::ok();
}

// Runs `todo` with up to a.jobs at once; each finished episode is appended to `results`.
std::size_t run_episodes(const Arguments& a, const std::vector<Episode>& todo,
                         const std::map<std::string, std::string>& world_hashes,
                         ResultsFile& results) {
  using clock = std::chrono::steady_clock;
  const auto begin = clock::now();
  std::vector<Running> running;
  std::size_t next = 0, finished = 0, errors = 0;
  double episode_seconds = 0.0;
  auto seconds_since = [](clock::time_point t) {
    return std::chrono::duration<double>(clock::now() - t).count();
  };
  while ((next < todo.size() && !g_interrupted) || !running.empty()) {
    while (!g_interrupted && next < todo.size() && running.size() < a.jobs) {
      const Episode& e = todo[next++];
      const std::string dir = a.out + "/episodes/" + safe_name(e.key());
      std::error_code ec;
      std::filesystem::create_directories(dir, ec);
      std::filesystem::remove(dir + "/summary.json", ec);
      EpisodeInputs inputs;
      if (!e.world.path.empty()) {
        const auto found = world_hashes.find(e.world.path);
        inputs.world_file = e.world.path;
        inputs.world_hash = found != world_hashes.end() ? found->second : "";
      }
      if (!e.load_map.empty()) {
        inputs.map_file = e.load_map;
        inputs.map_hash = file_hash(e.load_map);
      }
      const pid_t pid = launch(a, e, dir);
      if (pid < 0) {
        results.append(result_line(e, false, std::string("cannot fork: ") + std::strerror(errno),
                                   0.0, "", &a.identity, &inputs));
        ++finished;
        ++errors;
        continue;
      }
      running.push_back({pid, e, dir, clock::now(), false, false, inputs});
    }
    bool any = false;
    for (std::size_t k = 0; k < running.size();) {
      Running& r = running[k];
      int status = 0;
      const pid_t done = ::waitpid(r.pid, &status, WNOHANG);
      if (done == 0) {
        if (!r.killed && g_interrupted) {
          ::kill(-r.pid, SIGKILL);
          ::kill(r.pid, SIGKILL);
          r.killed = true;
          r.interrupted = true;
        } else if (!r.killed && seconds_since(r.start) > a.episode_timeout_s) {
          ::kill(-r.pid, SIGKILL);
          ::kill(r.pid, SIGKILL);
          r.killed = true;
        }
        ++k;
        continue;
      }
      any = true;
      if (r.interrupted) {
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        continue;
      }
      const double wall = seconds_since(r.start);
      episode_seconds += wall;
      bool ok = false;
      std::string message, summary;
      if (done < 0) {
        message = std::string("lost the episode process: ") + std::strerror(errno);
      } else if (r.killed) {
        char text[96];
        std::snprintf(text, sizeof text, "hung: killed after the %.0f s episode time limit",
                      a.episode_timeout_s);
        message = text;
      } else if (WIFSIGNALED(status)) {
        message = "crashed with signal " + std::to_string(WTERMSIG(status)) + " (" +
                  strsignal(WTERMSIG(status)) + "); log: " + r.dir + "/log.txt";
      } else if (WEXITSTATUS(status) != 0) {
        message = "sae-sim exited with status " + std::to_string(WEXITSTATUS(status)) + ": " +
                  last_line_of(r.dir + "/log.txt");
      } else {
        tools::JsonValue parsed;
        std::ifstream in(r.dir + "/summary.json");
        std::ostringstream text;
        text << in.rdbuf();
        summary = text.str();
        const Status s = tools::parse_json(summary, parsed, r.dir + "/summary.json");
        if (!s) {
          message = s.message();
        } else if (!parsed.is_object()) {
          message = r.dir + "/summary.json: not a JSON object";
        } else {
          ok = true;
        }
      }
      const Status w = results.append(
          result_line(r.episode, ok, message, wall, ok ? summary : "", &a.identity, &r.inputs));
      if (!w) std::fprintf(stderr, "sae-eval: %s\n", w.message().c_str());
      ++finished;
      if (!ok) {
        ++errors;
        std::fprintf(stderr, "sae-eval: %s: %s\n", r.episode.key().c_str(), message.c_str());
      }
      const double per_episode = episode_seconds / static_cast<double>(finished);
      const double left =
          per_episode * static_cast<double>(todo.size() - finished) / static_cast<double>(a.jobs);
      std::fprintf(stderr,
                   "[sae-eval] %zu/%zu episodes done (%zu errors), %.0f s elapsed, about %.0f s "
                   "left\n",
                   finished, todo.size(), errors, seconds_since(begin), left);
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return errors;
}

// world_errors: errors outside results.jsonl, which make the exit status kExitFailed as well.
int report(const Arguments& a, const std::vector<std::string>& notes_in, const std::string& command,
           std::size_t world_errors = 0) {
  std::vector<EpisodeResult> results;
  std::vector<std::string> notes = notes_in;
  const Status s = read_results(a.out + "/results.jsonl", results, notes);
  if (!s) {
    std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
    return tools::kExitBadInput;
  }
  const SuccessRule rule;
  const Aggregate agg = aggregate(results, rule);
  ReportInputs in;
  in.aggregate = &agg;
  in.rule = &rule;
  in.notes = notes;
  in.command = command;
  for (const Status& w : {write_summary_json(in, a.out + "/summary.json"), write_report(in, a.out)})
    if (!w) {
      std::fprintf(stderr, "sae-eval: %s\n", w.message().c_str());
      return tools::kExitRunError;
    }
  for (const auto& [name, f] : agg.by_strategy) {
    std::printf("%-6s episodes %zu  success %.3f  errors %zu", name.c_str(), f.episodes + f.errors,
                f.success_rate(), f.errors);
    if (f.navigation_tests + f.navigation_errors > 0)
      std::printf("  navigation success %.3f (%zu of %zu)  relocalisations %.0f (%.0f wrong)",
                  f.navigation_success_rate(), f.navigation_successes,
                  f.navigation_tests + f.navigation_errors, f.navigation_relocalisations,
                  f.navigation_relocalisations_wrong);
    std::printf("\n");
  }
  if (agg.navigation_relocalisation_ratio > 0.0)
    std::printf("relocalisations along the route sae/fe %.3f\n",
                agg.navigation_relocalisation_ratio);
  if (agg.time_pairs > 0)
    std::printf(
        "time ratio sae/fe %.3f (without GGS %.3f; 0: not in the summaries) over %zu "
        "pairs\n",
        agg.time_ratio, agg.time_ratio_without_ggs, agg.time_pairs);
  std::printf("wrote %s/summary.json and %s/report.md\n", a.out.c_str(), a.out.c_str());
  return agg.errors.empty() && world_errors == 0 ? tools::kExitOk : tools::kExitFailed;
}

// The eval set of `a` into a.out (the whole run of sae-eval, once per fault set with --faults).
int run_eval(const Arguments& a, const std::string& command) {
  Status s;
  std::error_code regular;
  if (!std::filesystem::is_regular_file(a.sim, regular) || ::access(a.sim.c_str(), X_OK) != 0) {
    std::fprintf(stderr, "sae-eval: %s: not an executable sae-sim (use --sim PATH)\n",
                 a.sim.c_str());
    return tools::kExitBadInput;
  }
  // Everything that can be checked is checked before the first episode: a bad --set or a map
  // that does not load would otherwise fail every episode, hours later.
  s = check_run_inputs(a);
  if (!s) {
    std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
    return tools::kExitBadInput;
  }
  std::vector<std::string> notes;
  std::vector<WorldSpec> worlds;
  std::size_t world_errors = 0;
  for (const std::string& dir : a.world_dirs) {
    std::vector<std::string> skipped;
    const Status w = find_worlds(dir, worlds, skipped);
    if (!w) {
      std::fprintf(stderr, "sae-eval: --worlds %s\n", w.message().c_str());
      return tools::kExitBadInput;
    }
    for (const std::string& k : skipped) {
      notes.push_back("--worlds " + k);
      std::fprintf(stderr, "sae-eval: --worlds %s\n", k.c_str());
    }
  }
  for (std::uint64_t g = 1; g <= a.generate; ++g)
    worlds.push_back({"generated-" + std::to_string(g), "", g});
  if (a.world_dirs.empty() && a.generate == 0) worlds.push_back({"generated-1", "", 1});
  const double episodes = static_cast<double>(worlds.size()) * static_cast<double>(a.seeds) *
                          static_cast<double>(a.drifts.size()) *
                          static_cast<double>(a.strategies.size());
  if (episodes > kMaxEpisodes) {
    std::fprintf(stderr,
                 "sae-eval: the set is %.0f episodes (%zu worlds x %llu seeds x %zu drift levels x "
                 "%zu strategies), more than the %.0f a set may have (split it into sets of fewer "
                 "worlds or seeds, each with its own --out)\n",
                 episodes, worlds.size(), static_cast<unsigned long long>(a.seeds), a.drifts.size(),
                 a.strategies.size(), kMaxEpisodes);
    return tools::kExitBadInput;
  }
  std::map<std::string, std::string> world_hashes;
  s = check_worlds_load(worlds, world_hashes);
  if (!s) {
    std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
    return tools::kExitBadInput;
  }
  const std::vector<Episode> all =
      shard(make_episodes(worlds, a.seeds, a.drifts, a.strategies), a.shard_index, a.shard_count);

  std::vector<EpisodeResult> previous;
  std::vector<std::string> warnings;
  s = read_results(a.out + "/results.jsonl", previous, warnings);
  for (std::size_t i = 0; s && i < previous.size(); ++i)
    s = check_identity(a.identity, previous[i],
                       a.out + "/results.jsonl line " + std::to_string(previous[i].line));
  if (s) s = check_recorded_inputs(previous, world_hashes, a.out + "/results.jsonl");
  if (!s) {
    std::fprintf(stderr,
                 "sae-eval: %s (resume with the build, settings and input files that made it, or "
                 "use another "
                 "--out)\n",
                 s.message().c_str());
    return tools::kExitBadInput;
  }
  for (const std::string& w : warnings) std::fprintf(stderr, "sae-eval: %s\n", w.c_str());
  std::set<std::string> done;
  for (const EpisodeResult& r : previous)
    if (r.ok || !a.retry_errors) done.insert(r.key());
  std::vector<Episode> todo;
  for (const Episode& e : all)
    if (done.count(e.key()) == 0) todo.push_back(e);
  std::fprintf(stderr, "[sae-eval] %zu episodes in this shard, %zu already recorded, %zu to run\n",
               all.size(), all.size() - todo.size(), todo.size());

  ResultsFile results;
  s = results.open(a.out + "/results.jsonl");
  if (!s) {
    std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
    return tools::kExitRunError;
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  run_episodes(a, todo, world_hashes, results);
  if (!g_interrupted && (a.relocalise_poses > 0 || a.navigate_poses > 0)) {
    // Second phase: on every exploration's saved map, the navigation and the set-down test.
    std::vector<EpisodeResult> recorded;
    std::vector<std::string> ignored;
    s = read_results(a.out + "/results.jsonl", recorded, ignored);
    if (!s) {
      std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
      return tools::kExitRunError;
    }
    std::set<std::string> explored, tested;
    for (const EpisodeResult& r : recorded) {
      if (r.ok && !is_map_test(r.strategy)) explored.insert(r.key());
      if (is_map_test(r.strategy) && (r.ok || !a.retry_errors)) tested.insert(r.key());
    }
    std::vector<Episode> tests;
    for (const Episode& e : all) {
      if (is_map_test(e.strategy) || explored.count(e.key()) == 0) continue;
      const std::string map = a.out + "/episodes/" + safe_name(e.key()) + "/map.saemap";
      std::error_code exists;
      if (!std::filesystem::exists(map, exists)) continue;  // an older run that saved no map
      if (a.relocalise_poses > 0) {
        const Episode t = relocalisation_of(e, map, a.relocalise_poses);
        if (tested.count(t.key()) == 0) tests.push_back(t);
      }
      if (a.navigate_poses > 0) {
        const Episode t = navigation_of(e, map, a.navigate_poses);
        if (tested.count(t.key()) == 0) tests.push_back(t);
      }
    }
    std::fprintf(stderr, "[sae-eval] %zu tests on saved maps to run\n", tests.size());
    run_episodes(a, tests, world_hashes, results);
  }
  if (g_interrupted) {
    std::fprintf(stderr, "sae-eval: interrupted; finished episodes are in %s/results.jsonl\n",
                 a.out.c_str());
    return tools::kExitInterruptedBase + SIGINT;
  }
  return report(a, notes, command, world_errors);
}

// --faults FILE: the set without faults, then with each fault, each in its own folder; the table.
int run_fault_sweep(const Arguments& a, const std::string& command) {
  std::vector<FaultSet> sets;
  const Status read = read_fault_sets(a.faults, sets);
  if (!read) {
    std::fprintf(stderr, "sae-eval: --faults %s\n", read.message().c_str());
    return tools::kExitBadInput;
  }
  sets.insert(sets.begin(), FaultSet{"none", {}});
  int status = tools::kExitOk;
  std::vector<FaultRow> rows;
  for (const FaultSet& set : sets) {
    Arguments b = a;
    b.out = a.out + "/" + set.name;
    b.settings.insert(b.settings.end(), set.settings.begin(), set.settings.end());
    b.identity = {tools::version_text(),
                  identity_settings(b.duration_s, b.relocalise_poses, b.navigate_poses,
                                    identity_settings_list(b))};
    if (!a.report_only) {
      const Status folder = tools::prepare_output_folder(b.out, "--out");
      if (!folder) {
        std::fprintf(stderr, "sae-eval: %s\n", folder.message().c_str());
        return tools::kExitRunError;
      }
      std::fprintf(stderr, "[sae-eval] fault set %s\n", set.name.c_str());
      const int code = run_eval(b, command + " (fault set " + set.name + ")");
      if (g_interrupted) return code;
      if (code == tools::kExitBadInput || code == tools::kExitRunError) return code;
      if (code != tools::kExitOk) status = code;
    }
    std::vector<EpisodeResult> results;
    std::vector<std::string> warnings;
    const Status r = read_results(b.out + "/results.jsonl", results, warnings);
    if (!r) {
      std::fprintf(stderr, "sae-eval: %s\n", r.message().c_str());
      return tools::kExitBadInput;
    }
    rows.push_back(fault_row(set.name, results, SuccessRule{}));
  }
  const std::string table = "# Fault sweep\n\n`" + command + "`\n\n" + fault_table(rows, 5.0);
  std::ofstream out(a.out + "/faults.md", std::ios::trunc);
  out << table;
  out.close();
  if (!out) {
    std::fprintf(stderr, "sae-eval: %s/faults.md: cannot write\n", a.out.c_str());
    return tools::kExitRunError;
  }
  std::fputs(table.c_str(), stdout);
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments a;
  Status s = parse_arguments(argc, argv, a);
  if (!s) return tools::refuse_command_line("sae-eval", s, kUsage);
  a.identity = {tools::version_text(),
                identity_settings(a.duration_s, a.relocalise_poses, a.navigate_poses,
                                  identity_settings_list(a))};
  std::string command = "sae-eval";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  s = tools::prepare_output_folder(a.out, "--out");
  if (!s) {
    std::fprintf(stderr, "sae-eval: %s\n", s.message().c_str());
    return tools::kExitRunError;
  }
  if (a.report_only && !a.faults.empty()) return run_fault_sweep(a, command);
  if (a.report_only) return report(a, {}, "");
  if (a.merge) {
    // Every shard's records, latest per episode, into one results.jsonl.
    std::vector<std::string> notes;
    std::map<std::string, std::string> lines;
    std::vector<std::string> order;
    std::optional<RunIdentity> merge_identity;
    std::string merge_identity_where;
    std::map<std::string, std::pair<std::string, std::string>> world_hashes;  // file: hash, where
    for (const std::string& dir : a.merge_dirs) {
      // A shard left out, or one made by another build or with other settings, would make the
      // merged figures silently wrong: refused before anything is written.
      const Status readable = check_input_file(dir + "/results.jsonl", std::uint64_t{4} << 30);
      std::ifstream in(dir + "/results.jsonl");
      if (!readable || !in) {
        std::fprintf(stderr, "sae-eval: --merge: %s\n",
                     (readable ? Status::error(dir + "/results.jsonl: cannot open") : readable)
                         .message()
                         .c_str());
        return tools::kExitBadInput;
      }
      std::string line;
      for (std::size_t n = 1; std::getline(in, line); ++n) {
        EpisodeResult r;
        const std::string where = dir + "/results.jsonl line " + std::to_string(n);
        const Status p = parse_result_line(line, where, r);
        if (!p) {
          if (line.find_first_not_of(" \t\r") != std::string::npos) notes.push_back(p.message());
          continue;
        }
        if (r.has_identity && !merge_identity) {
          merge_identity = r.identity;
          merge_identity_where = where;
        }
        const Status same =
            merge_identity ? check_identity(*merge_identity, r, where) : Status::ok();
        if (!same) {
          std::fprintf(stderr, "sae-eval: --merge: %s (%s has the other)\n", same.message().c_str(),
                       merge_identity_where.c_str());
          return tools::kExitBadInput;
        }
        // Shards that ran one world file with different contents measured two worlds.
        if (!r.inputs.world_file.empty()) {
          const auto [first, inserted] =
              world_hashes.insert({r.inputs.world_file, {r.inputs.world_hash, where}});
          if (!inserted && first->second.first != r.inputs.world_hash) {
            std::fprintf(stderr,
                         "sae-eval: --merge: %s: episode %s ran on the world file %s with hash %s, "
                         "%s on one with hash %s\n",
                         where.c_str(), r.key().c_str(), r.inputs.world_file.c_str(),
                         r.inputs.world_hash.c_str(), first->second.second.c_str(),
                         first->second.first.c_str());
            return tools::kExitBadInput;
          }
        }
        if (lines.find(r.key()) == lines.end()) order.push_back(r.key());
        lines[r.key()] = line;
      }
    }
    std::ofstream out(a.out + "/results.jsonl", std::ios::trunc);
    for (const std::string& k : order) out << lines[k] << "\n";
    out.close();
    if (!out) {
      std::fprintf(stderr, "sae-eval: %s/results.jsonl: cannot write\n", a.out.c_str());
      return tools::kExitRunError;
    }
    for (const std::string& n : notes) std::fprintf(stderr, "sae-eval: %s\n", n.c_str());
    return report(a, notes, command);
  }

  if (a.sim.empty()) a.sim = self_dir(argv[0]) + "/sae-sim";
  if (a.faults.empty()) return run_eval(a, command);
  return run_fault_sweep(a, command);
}
