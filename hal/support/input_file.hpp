#pragma once
// Reading an input file a user named (a world, a configuration, a board file, a saved map, a log,
// a pose graph): start-up only. A path that is not a regular file is refused before it is opened,
// since a folder reads as nothing, a FIFO blocks the open forever and a device such as /dev/zero
// never ends; a file larger than the caller's limit is refused before it is read. Every refusal
// names the path and why.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae {

// Checks that `path` names a regular file (symbolic links followed) of at most max_bytes; `size`
// (optional) gets its size.
Status check_input_file(const std::string& path, std::uint64_t max_bytes,
                        std::uint64_t* size = nullptr);
// check_input_file(), then the whole file into `out`.
Status read_input_file(const std::string& path, std::uint64_t max_bytes, std::string& out);
Status read_input_file(const std::string& path, std::uint64_t max_bytes,
                       std::vector<std::uint8_t>& out);

}  // namespace sae
