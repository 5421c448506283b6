#pragma once
// What the tools' command lines share: a flag's value taken with the error that names a missing
// one, the flags every tool answers alike (--help, --version, an unknown one), and how main
// refuses a command line. Each tool keeps its own flags and their checks.
#include <cstddef>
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

// Flags as table rows, for a tool's arguments struct: one that takes a file's or a folder's name
// into a text field, {"--out", "a folder", &Arguments::out} (take_flag_value's "--out needs a
// folder" when it is the last argument), and a switch that sets a field, {"--quiet",
// &Arguments::quiet}.
template <class Arguments>
struct NameFlag {
  const char* flag;
  const char* what;
  std::string Arguments::*field;
};
template <class Arguments>
struct SwitchFlag {
  const char* flag;
  bool Arguments::*field;
};
// The row of `table` for `flag`, or nullptr.
template <class Row, std::size_t N>
const Row* find_flag(const Row (&table)[N], const std::string& flag) {
  for (const Row& row : table)
    if (flag == row.flag) return &row;
  return nullptr;
}

// main's answer to a refused command line: "tool: message" and `usage` on stderr; returns
// kExitBadInput for main to return.
int refuse_command_line(const char* tool, const Status& refusal, const char* usage);

}  // namespace sae::tools
