#pragma once
// The version every tool prints for --version: the project version and the source tree it was
// built from (`git describe --always --dirty` at configure time, "unknown" outside a checkout).
// Only --version and the non-deterministic run records (sae-eval's results.jsonl) read it; no
// deterministic output depends on it.
#include <string>

namespace sae::tools {

// "0.1.0 (588b7c0-dirty)".
std::string version_text();
// Prints "<tool> <version_text()>" and the build's compiler and type to stdout.
void print_version(const char* tool);

}  // namespace sae::tools
