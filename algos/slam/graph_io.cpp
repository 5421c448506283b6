#include "algos/slam/graph_io.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "algos/slam/optimizer.hpp"
#include "hal/support/input_file.hpp"
#include "hal/support/number_text.hpp"

namespace sae::algos::slam {

namespace {

constexpr double kMaxGraphTranslationM = 1e6;
constexpr double kMaxGraphAngleRad = 1e4;
// Information entries: the shared graphs reach 2.7e12 (carlone INTEL) and their eigenvalues
// span at most ~1e11; beyond 1e15, or a smallest eigenvalue under 1e-15 of the largest, the
// optimiser's normal equations lose every digit of the weaker edges (1e300 squares to inf), so
// such a matrix is a unit or format error, though finite and positive definite.
constexpr double kMaxInformation = 1e15;
constexpr double kMinInformationEigenvalueRatio = 1e-15;

struct VertexRecord {
  long long id;
  Pose2 pose;
  std::size_t line;
};

struct EdgeRecord {
  long long from, to;
  Pose2 measurement;
  Eigen::Matrix3d information;
  std::size_t line;
};

// Splits on blanks; returns the number of tokens (at most `capacity`, plus one if more exist).
std::size_t tokenize(const std::string& line, std::vector<std::string>* tokens) {
  tokens->clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    tokens->push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens->size();
}

class LineError {
 public:
  LineError(const std::string& name, std::size_t line) : name_(name), line_(line) {}
  Status operator()(const std::string& what) const {
    return Status::error(name_ + ":" + std::to_string(line_) + ": " + what);
  }

 private:
  const std::string& name_;
  std::size_t line_;
};

// "inf" or "nan" (any case, any sign): a number, but not a finite one.
bool names_non_finite(const std::string& token) {
  std::string lower;
  for (const char ch : token) lower += static_cast<char>(ch >= 'A' && ch <= 'Z' ? ch + 32 : ch);
  return lower.find("inf") != std::string::npos || lower.find("nan") != std::string::npos;
}

bool parse_id(const std::string& token, long long* value) {
  std::int64_t v = 0;
  if (!parse_integer(token, v)) return false;
  *value = v;
  return true;
}

}  // namespace

Status read_graph_text(const std::string& text, const std::string& name, GraphFileFormat format,
                       PoseGraph* graph, GraphFileInfo* info, const PoseGraphOptions& minimum) {
  GraphFileInfo local;
  std::vector<VertexRecord> vertices;
  std::vector<EdgeRecord> edges;
  std::vector<std::string> tokens;
  GraphFileFormat found = GraphFileFormat::automatic;
  std::istringstream stream(text);
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(stream, line)) {
    ++line_number;
    const LineError error(name, line_number);
    if (tokenize(line, &tokens) == 0) continue;
    if (tokens[0][0] == '#') continue;
    const std::string& tag = tokens[0];
    const bool g2o_tag = tag == "VERTEX_SE2" || tag == "EDGE_SE2";
    const bool toro_tag = tag == "VERTEX2" || tag == "EDGE2";
    if (!g2o_tag && !toro_tag) {
      ++local.skipped_records;
      continue;
    }
    const GraphFileFormat tag_format = g2o_tag ? GraphFileFormat::g2o : GraphFileFormat::toro;
    if (format != GraphFileFormat::automatic && tag_format != format) {
      return error("tag " + tag + " belongs to the " + (g2o_tag ? "g2o" : "TORO") +
                   " format but the file is read as " + (g2o_tag ? "TORO" : "g2o"));
    }
    if (found != GraphFileFormat::automatic && found != tag_format) {
      return error("tag " + tag + " mixes g2o and TORO records in one file");
    }
    found = tag_format;
    const bool vertex = tag == "VERTEX_SE2" || tag == "VERTEX2";
    const std::size_t expected = vertex ? 5 : 12;
    if (tokens.size() != expected) {
      return error(tag + " needs " + std::to_string(expected - 1) + " fields, found " +
                   std::to_string(tokens.size() - 1));
    }
    long long id_a = 0, id_b = 0;
    if (!parse_id(tokens[1], &id_a) || id_a < 0) {
      return error(tag + ": id '" + tokens[1] + "' is not a non-negative integer");
    }
    if (!vertex && (!parse_id(tokens[2], &id_b) || id_b < 0)) {
      return error(tag + ": id '" + tokens[2] + "' is not a non-negative integer");
    }
    const std::size_t first_number = vertex ? 2 : 3;
    double values[9] = {};
    for (std::size_t t = first_number; t < expected; ++t) {
      double& v = values[t - first_number];
      if (!parse_real(tokens[t], v)) {
        return error(tag + ": field " + std::to_string(t) + " '" + tokens[t] +
                     (names_non_finite(tokens[t]) ? "' is not finite" : "' is not a number"));
      }
    }
    // Legal numbers, absurd as poses: the shared 2D graphs stay within 900 m and 5 rad; 1e6 m
    // or 1e4 rad is a unit or format error, and far beyond it the optimiser's sums lose every
    // digit (1e308 overflows).
    for (std::size_t t = 0; t < 3; ++t) {
      const double limit = t < 2 ? kMaxGraphTranslationM : kMaxGraphAngleRad;
      if (std::abs(values[t]) > limit)
        return error(tag + ": field " + std::to_string(first_number + t) + " '" +
                     tokens[first_number + t] + "' is beyond " + (t < 2 ? "1e6 m" : "1e4 rad"));
    }
    if (vertex) {
      vertices.push_back({id_a, {values[0], values[1], values[2]}, line_number});
      ++local.vertices;
      continue;
    }
    if (id_a == id_b) return error(tag + ": edge from vertex " + tokens[1] + " to itself");
    EdgeRecord record{
        id_a, id_b, {values[0], values[1], values[2]}, Eigen::Matrix3d::Zero(), line_number};
    Eigen::Matrix3d& m = record.information;
    const double* in = values + 3;
    if (g2o_tag) {  // I11 I12 I13 I22 I23 I33
      m << in[0], in[1], in[2], in[1], in[3], in[4], in[2], in[4], in[5];
    } else {  // I_xx I_xy I_yy I_tt I_xt I_yt
      m << in[0], in[1], in[4], in[1], in[2], in[5], in[4], in[5], in[3];
    }
    for (std::size_t t = 3; t < 9; ++t)
      if (std::abs(values[t]) > kMaxInformation)
        return error(tag + " " + tokens[1] + " " + tokens[2] + ": information field " +
                     std::to_string(first_number + t) + " '" + tokens[first_number + t] +
                     "' is beyond 1e15");
    if (!information_is_valid(m)) {
      return error(tag + " " + tokens[1] + " " + tokens[2] +
                   ": information matrix is not positive definite");
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(m, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d lambda = eigen.eigenvalues();  // ascending
    if (eigen.info() != Eigen::Success ||
        !(lambda(0) >= kMinInformationEigenvalueRatio * lambda(2))) {
      char span[96];
      std::snprintf(span, sizeof span, "%.3g to %.3g", lambda(0), lambda(2));
      return error(tag + " " + tokens[1] + " " + tokens[2] +
                   ": information matrix is nearly singular (eigenvalues " + span +
                   ", a ratio under 1e-15)");
    }
    edges.push_back(record);
    ++local.edges;
  }
  if (vertices.empty() && edges.empty()) {
    return Status::error(name + ": no VERTEX or EDGE records (empty file or unknown format)");
  }

  // Node ids: from the VERTEX lines, else from the edges.
  local.has_vertices = !vertices.empty();
  if (!local.has_vertices) {
    for (const EdgeRecord& e : edges) {
      vertices.push_back({e.from, Pose2(), e.line});
      vertices.push_back({e.to, Pose2(), e.line});
    }
  }
  std::stable_sort(vertices.begin(), vertices.end(),
                   [](const VertexRecord& a, const VertexRecord& b) { return a.id < b.id; });
  if (local.has_vertices) {
    for (std::size_t i = 1; i < vertices.size(); ++i) {
      if (vertices[i].id == vertices[i - 1].id) {
        return LineError(name, vertices[i].line)(
            "duplicate vertex id " + std::to_string(vertices[i].id) + " (first defined on line " +
            std::to_string(vertices[i - 1].line) + ")");
      }
    }
  } else {
    vertices.erase(
        std::unique(vertices.begin(), vertices.end(),
                    [](const VertexRecord& a, const VertexRecord& b) { return a.id == b.id; }),
        vertices.end());
  }

  PoseGraphOptions options = minimum;
  options.max_nodes = std::max(options.max_nodes, vertices.size());
  options.max_edges = std::max(options.max_edges, edges.size());
  const Status reserved = graph->reserve(options);
  if (!reserved) return reserved.with_context(name);
  for (const VertexRecord& v : vertices) {
    const GraphStatus s = graph->add_node(v.pose, 0, 0, nullptr, v.id);
    if (s != GraphStatus::ok) {
      return LineError(name,
                       v.line)(std::string("vertex ") + std::to_string(v.id) + ": " + to_string(s));
    }
  }
  auto index_of = [&vertices](long long id) -> std::int32_t {
    const auto it =
        std::lower_bound(vertices.begin(), vertices.end(), id,
                         [](const VertexRecord& v, long long value) { return v.id < value; });
    if (it == vertices.end() || it->id != id) return -1;
    return static_cast<std::int32_t>(it - vertices.begin());
  };
  for (const EdgeRecord& e : edges) {
    const std::int32_t from = index_of(e.from), to = index_of(e.to);
    const LineError error(name, e.line);
    if (from < 0 || to < 0) {
      return error("edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) +
                   " references vertex id " + std::to_string(from < 0 ? e.from : e.to) +
                   " that no VERTEX line defines");
    }
    const EdgeKind kind = e.to == e.from + 1 ? EdgeKind::odometry : EdgeKind::loop_closure;
    const GraphStatus s = graph->add_edge(from, to, e.measurement, e.information, kind);
    if (s != GraphStatus::ok) {
      return error("edge " + std::to_string(e.from) + " -> " + std::to_string(e.to) + ": " +
                   to_string(s));
    }
  }
  if (!local.has_vertices) {
    const Status chained = initialize_odometry(*graph);
    if (!chained) return chained.with_context(name + ": no VERTEX lines, odometry chaining failed");
  }
  local.format = found;
  if (info != nullptr) *info = local;
  return Status::ok();
}

Status read_graph_file(const std::string& path, GraphFileFormat format, PoseGraph* graph,
                       GraphFileInfo* info, const PoseGraphOptions& minimum) {
  std::string content;
  // The largest shared 2D graphs are a few MB; 1 GiB is tens of millions of records.
  const Status read = read_input_file(path, 1u << 30, content);
  if (!read) return read;
  return read_graph_text(content, path, format, graph, info, minimum);
}

Status write_g2o(const std::string& path, const PoseGraph& graph) {
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) return Status::error(path + ": cannot open for writing");
  bool ok = true;
  for (std::size_t i = 0; i < graph.node_count() && ok; ++i) {
    const PoseNode& n = graph.node(i);
    ok = std::fprintf(file, "VERTEX_SE2 %lld %.17g %.17g %.17g\n",
                      static_cast<long long>(n.external_id), n.pose.x, n.pose.y, n.pose.yaw) > 0;
  }
  for (std::size_t k = 0; k < graph.edge_count() && ok; ++k) {
    const PoseEdge& e = graph.edge(k);
    const Eigen::Matrix3d& m = e.information;
    ok = std::fprintf(
             file, "EDGE_SE2 %lld %lld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
             static_cast<long long>(graph.node(static_cast<std::size_t>(e.from)).external_id),
             static_cast<long long>(graph.node(static_cast<std::size_t>(e.to)).external_id),
             e.measurement.x, e.measurement.y, e.measurement.yaw, m(0, 0), m(0, 1), m(0, 2),
             m(1, 1), m(1, 2), m(2, 2)) > 0;
  }
  ok = (std::fclose(file) == 0) && ok;
  if (!ok) return Status::error(path + ": write error");
  return Status::ok();
}

}  // namespace sae::algos::slam
