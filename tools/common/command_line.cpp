#include "tools/common/command_line.hpp"

#include <cstdio>
#include <cstdlib>

#include "tools/common/exit_codes.hpp"
#include "tools/common/version.hpp"

namespace sae::tools {

Status take_flag_value(int argc, char** argv, int& i, const char* what, std::string& out) {
  if (i + 1 >= argc) return Status::error(std::string(argv[i]) + " needs " + what);
  out = argv[++i];
  return Status::ok();
}

Status answer_common_flag(const std::string& flag, const char* tool, const char* usage) {
  if (flag == "--help" || flag == "-h") {
    std::fputs(usage, stdout);
    std::exit(kExitOk);
  }
  if (flag == "--version") {
    print_version(tool);
    std::exit(kExitOk);
  }
  return Status::error("unknown argument '" + flag + "'");
}

int refuse_command_line(const char* tool, const Status& refusal, const char* usage) {
  std::fprintf(stderr, "%s: %s\n%s", tool, refusal.message().c_str(), usage);
  return kExitBadInput;
}

}  // namespace sae::tools
