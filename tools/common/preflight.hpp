#pragma once
// What a tool checks before a long run, so that no error found at its end loses the run: the
// output folder and every output file can be written. Each check writes and removes a small probe
// file, which is what answers the question (permissions, a read-only or full file system, a path
// through a file); start-up only.
#include <string>

#include "hal/support/status.hpp"

namespace sae::tools {

// Creates `dir` (and its parents) when absent; refuses a path that is not a folder or a folder
// that cannot be written, naming `what` ("--out") and the path.
Status prepare_output_folder(const std::string& dir, const std::string& what);
// `path` can be created or replaced: not a folder, its folder exists and can be written. Leaves
// nothing behind.
Status check_output_file(const std::string& path, const std::string& what);

}  // namespace sae::tools
