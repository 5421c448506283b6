#pragma once
// Pose-graph files: g2o 2D (VERTEX_SE2 / EDGE_SE2, information upper triangle I11 I12 I13 I22 I23
// I33) and TORO / HOG-Man 2D (VERTEX2 / EDGE2, information I_xx I_xy I_yy I_tt I_xt I_yt).
// Start-up only (allocates). Every problem is reported as "file:line: what".
//
// Defined results:
// * Lines starting with '#' and blank lines are ignored; unknown tags (EQUIV, FIX, ...) are
//   skipped and counted in GraphFileInfo::skipped_records (FIX is not honoured: the anchor is
//   always the smallest id).
// * Nodes are ordered by id (node index = rank of the id); the smallest id is the anchor.
// * A file without any VERTEX line takes its node ids from the edges and its initial guess from
//   odometry chaining (initialize_odometry, anchor at the origin); has_vertices = false.
// * Errors: a malformed or short record, a non-finite number, a negative id, a duplicate vertex
//   id, a self-loop, an edge to an id with no VERTEX line (when the file has VERTEX lines), an
//   information matrix that is not positive definite, a tag of the other format in a file read
//   with an explicit format, an empty file (no vertices and no edges), a graph whose odometry
//   chaining cannot reach every node (disconnected, only when there are no VERTEX lines).
#include <cstddef>
#include <string>

#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

enum class GraphFileFormat : unsigned char { automatic, g2o, toro };

struct GraphFileInfo {
  GraphFileFormat format = GraphFileFormat::automatic;  // the format actually found
  std::size_t vertices = 0;                             // VERTEX records read
  std::size_t edges = 0;                                // EDGE records read
  std::size_t skipped_records = 0;                      // unknown tags skipped
  bool has_vertices = false;  // false: the initial guess came from odometry chaining
};

// Reads `path` into `graph` (reserved here with max(minimum capacities, file counts)).
Status read_graph_file(const std::string& path, GraphFileFormat format, PoseGraph* graph,
                       GraphFileInfo* info, const PoseGraphOptions& minimum = PoseGraphOptions());
// The same on text already in memory; `name` stands for the file name in messages.
Status read_graph_text(const std::string& text, const std::string& name, GraphFileFormat format,
                       PoseGraph* graph, GraphFileInfo* info,
                       const PoseGraphOptions& minimum = PoseGraphOptions());
// Writes g2o 2D with 17 significant digits (reads back bit-identical), node ids = external ids.
Status write_g2o(const std::string& path, const PoseGraph& graph);

}  // namespace sae::algos::slam
