#pragma once
// What the tools' command lines share: a flag's value taken with the error that names a missing
// one, the flags every tool answers alike (--help, --version, an unknown one), and how main
// refuses a command line. Each tool keeps its own flags and their checks.
#include <string>

#include "hal/support/status.hpp"

namespace sae::tools {

// The value of the flag at argv[i], the next argument, into `out` (i moves onto it), or the
// error "FLAG needs WHAT" ("--out needs a folder") when the flag is the last argument.
Status take_flag_value(int argc, char** argv, int& i, const char* what, std::string& out);

// The end of a tool's chain of flags: --help or -h prints `usage` to stdout and exits kExitOk,
// --version prints `tool`'s version and exits kExitOk; any other flag is refused ("unknown
// argument '--x'").
Status answer_common_flag(const std::string& flag, const char* tool, const char* usage);

// main's answer to a refused command line: "tool: message" and `usage` on stderr; returns
// kExitBadInput for main to return.
int refuse_command_line(const char* tool, const Status& refusal, const char* usage);

}  // namespace sae::tools
