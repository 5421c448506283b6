// The output files every tool writes (moved here from outputs.cpp so that the device tool,
// which must not link OpenCV, shares them with sae-sim).
#include "tools/common/run_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace sae::tools {

Status write_ros_map(const algos::OccupancyGrid& grid, const std::string& pgm_path,
                     const std::string& yaml_path) {
  std::ofstream pgm(pgm_path, std::ios::binary);
  if (!pgm) return Status::error(pgm_path + ": cannot write");
  pgm << "P5\n# sae map\n" << grid.width() << " " << grid.height() << "\n255\n";
  std::vector<char> row(static_cast<std::size_t>(grid.width()));
  for (int y = grid.height() - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width(); ++x) {
      const auto s = grid.state({x, y});
      row[static_cast<std::size_t>(x)] = static_cast<char>(
          s == algos::CellState::free ? 254 : (s == algos::CellState::occupied ? 0 : 205));
    }
    pgm.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  if (!pgm) return Status::error(pgm_path + ": write failed");
  std::ofstream yaml(yaml_path);
  if (!yaml) return Status::error(yaml_path + ": cannot write");
  const std::string image = pgm_path.substr(pgm_path.find_last_of('/') + 1);
  char buffer[256];
  std::snprintf(buffer, sizeof buffer,
                "image: %s\nmode: trinary\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
                image.c_str(), grid.resolution_m(), grid.origin().x, grid.origin().y);
  yaml << buffer;
  return yaml ? Status::ok() : Status::error(yaml_path + ": write failed");
}

Status write_tum(const std::string& path, const std::vector<hal::TimeNs>& stamps,
                 const std::vector<Pose2>& poses) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Status::error(path + ": cannot write");
  const std::size_t n = std::min(stamps.size(), poses.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& p = poses[i];
    std::fprintf(f, "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", hal::to_seconds(stamps[i]), p.x, p.y,
                 std::sin(0.5 * p.yaw), std::cos(0.5 * p.yaw));
  }
  const bool ok = std::fclose(f) == 0;
  return ok ? Status::ok() : Status::error(path + ": write failed");
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", ch);
          out += buffer;
        } else {
          out += ch;
        }
    }
  }
  return out;
}

void JsonWriter::key(const char* k) {
  if (!first_.empty()) {
    if (!first_.back()) text_ += ",";
    first_.back() = false;
    text_ += "\n" + std::string(2 * first_.size(), ' ');
  }
  if (k) text_ += "\"" + json_escape(k) + "\": ";
}
void JsonWriter::open(const char* k, char bracket) {
  key(k);
  text_ += bracket;
  first_.push_back(true);
}
void JsonWriter::close(char bracket) {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) text_ += "\n" + std::string(2 * first_.size(), ' ');
  text_ += bracket;
}
JsonWriter& JsonWriter::begin_object(const char* k) {
  open(k, '{');
  return *this;
}
JsonWriter& JsonWriter::end_object() {
  close('}');
  if (first_.empty()) text_ += "\n";  // the end of the document
  return *this;
}
JsonWriter& JsonWriter::begin_array(const char* k) {
  open(k, '[');
  return *this;
}
JsonWriter& JsonWriter::end_array() {
  close(']');
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, double v) {
  key(k);
  if (!std::isfinite(v)) {
    text_ += "null";
  } else {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.10g", v);
    text_ += buffer;
  }
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, std::uint64_t v) {
  key(k);
  text_ += std::to_string(v);
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, std::int64_t v) {
  key(k);
  text_ += std::to_string(v);
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, bool v) {
  key(k);
  text_ += v ? "true" : "false";
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, const std::string& v) {
  key(k);
  text_ += "\"" + json_escape(v) + "\"";
  return *this;
}
Status JsonWriter::write(const std::string& path) const {
  std::ofstream out(path);
  if (!out) return Status::error(path + ": cannot write");
  out << text_;
  return out ? Status::ok() : Status::error(path + ": write failed");
}

namespace {
void write_summary(JsonWriter& json, const char* key, const engine::HistogramSummary& s) {
  json.begin_object(key)
      .value("median", s.median)
      .value("p99", s.p99)
      .value("max", s.max)
      .end_object();
}
}  // namespace

void write_tick_statistics(JsonWriter& json, const engine::TickStatistics& statistics) {
  write_summary(json, "tick_compute_ms", statistics.compute_ms());
  write_summary(json, "hal_read_ms", statistics.hal_read_ms());
  write_summary(json, "tick_work_units", statistics.work_units());
  json.begin_object("tick_stage_ms");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    write_summary(json, engine::to_string(stage), statistics.stage_ms(stage));
  }
  json.end_object().begin_object("tick_stage_work_units");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    write_summary(json, engine::to_string(stage), statistics.stage_work_units(stage));
  }
  json.end_object().begin_object("tick_stage_work_budget");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    json.value(engine::to_string(stage), statistics.budget(stage));
  }
  json.end_object().begin_object("tick_stage_budget_overruns");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    json.value(engine::to_string(stage), statistics.budget_overruns(stage));
  }
  json.end_object();
}

}  // namespace sae::tools
