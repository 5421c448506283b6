// CMake passes the version as a definition of this file only, and writes the git description
// into a header at build time (cmake/git_describe.cmake), so that a new commit recompiles one
// file and --version never names an older commit than the one built.
#include "tools/common/version.hpp"

#include <cstdio>

#if __has_include("sae_git_describe.h")
#include "sae_git_describe.h"
#endif

#ifndef SAE_VERSION
#define SAE_VERSION "unknown"
#endif
#ifndef SAE_GIT_DESCRIBE
#define SAE_GIT_DESCRIBE "unknown"
#endif
#ifndef SAE_BUILD_TYPE
#define SAE_BUILD_TYPE ""
#endif

namespace sae::tools {

std::string version_text() { return std::string(SAE_VERSION) + " (" + SAE_GIT_DESCRIBE + ")"; }

void print_version(const char* tool) {
  std::printf("%s %s\nbuilt with %s, %s\n", tool, version_text().c_str(), __VERSION__,
              SAE_BUILD_TYPE);
}

}  // namespace sae::tools
