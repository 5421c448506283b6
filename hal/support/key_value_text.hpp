#pragma once
// `key = value` text, the one line format of the project's settings: configuration files, board
// files, and the settings a replay log records. '#' starts a comment, blank lines are skipped,
// blanks (space, tab, carriage return) around the key and the value are dropped. What a key means
// is the caller's (a SettingsRegistry, a board's key table); this reads the lines only.
#include <cstdint>
#include <functional>
#include <string>

#include "hal/support/status.hpp"

namespace sae {

// One line's key and value, with `where` naming the line in messages ("a.conf:12").
using KeyValueApply = std::function<Status(const std::string& key, const std::string& value,
                                           const std::string& where)>;

// `text` without the blanks at either end.
std::string trim_blanks(const std::string& text);

// Hands each `key = value` line of `text` to `apply`, naming line n (from 1) where_line(n); stops
// at the first error. A line that is not blank and has no '=' is refused by its name.
Status apply_key_value_text(const std::string& text,
                            const std::function<std::string(int line)>& where_line,
                            const KeyValueApply& apply);

// read_input_file(path, max_bytes), then apply_key_value_text() naming line n "path:n". A file
// that cannot be read is refused with `what` ("configuration file") as context. Start-up only.
Status apply_key_value_file(const std::string& path, std::uint64_t max_bytes,
                            const std::string& what, const KeyValueApply& apply);

}  // namespace sae
