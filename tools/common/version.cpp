// CMake passes the version and the git description as definitions of this file only, so that a
// new commit recompiles one file.
#include "tools/common/version.hpp"

#include <cstdio>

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
