// The build record of this binary. CMake passes the commit (at configure time), the compiler, the
// target processor and the flags as definitions of this file only.
#include "platform/replay/log_format.hpp"

#ifndef SAE_BUILD_COMMIT
#define SAE_BUILD_COMMIT "unknown"
#endif
#ifndef SAE_BUILD_COMPILER
#define SAE_BUILD_COMPILER "unknown"
#endif
#ifndef SAE_BUILD_TARGET
#define SAE_BUILD_TARGET "unknown"
#endif
#ifndef SAE_BUILD_FLAGS
#define SAE_BUILD_FLAGS ""
#endif

namespace sae::replay {

BuildRecord this_build() {
  BuildRecord b;
  b.commit = SAE_BUILD_COMMIT;
  b.compiler = std::string(SAE_BUILD_COMPILER) + " (" + __VERSION__ + ")";
  b.target = SAE_BUILD_TARGET;
  b.flags = SAE_BUILD_FLAGS;
  return b;
}

}  // namespace sae::replay
