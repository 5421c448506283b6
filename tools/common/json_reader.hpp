#pragma once
// The tools' names for the project's one JSON reader, platform/files/json_reader.hpp (shared with
// the simulator's world loaders, which may not include tools/).
#include "platform/files/json_reader.hpp"

namespace sae::tools {

using files::JsonReadOptions;
using files::JsonValue;
using files::parse_json;
using files::read_json_file;

}  // namespace sae::tools
