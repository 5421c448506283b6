#include "hal/support/key_value_text.hpp"

#include "hal/support/input_file.hpp"

namespace sae {

std::string trim_blanks(const std::string& text) {
  const auto b = text.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = text.find_last_not_of(" \t\r");
  return text.substr(b, e - b + 1);
}

Status apply_key_value_text(const std::string& text,
                            const std::function<std::string(int line)>& where_line,
                            const KeyValueApply& apply) {
  std::size_t start = 0;
  for (int number = 1; start < text.size(); ++number) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim_blanks(line);
    if (line.empty()) continue;
    const std::string where = where_line(number);
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      return Status::error(where + ": expected 'key = value', got '" + line + "'");
    const Status s =
        apply(trim_blanks(line.substr(0, eq)), trim_blanks(line.substr(eq + 1)), where);
    if (!s) return s;
  }
  return Status::ok();
}

Status apply_key_value_file(const std::string& path, std::uint64_t max_bytes,
                            const std::string& what, const KeyValueApply& apply) {
  std::string text;
  const Status read = read_input_file(path, max_bytes, text);
  if (!read) return read.with_context(what);
  return apply_key_value_text(
      text, [&path](int line) { return path + ":" + std::to_string(line); }, apply);
}

}  // namespace sae
