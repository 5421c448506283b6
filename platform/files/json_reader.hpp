#pragma once
// The project's one JSON reader, strict RFC 8259: objects, arrays, numbers (no leading zeros),
// strings (\u escapes as UTF-8), true/false/null. The tools read summary.json and results.jsonl
// with it, the simulator's world loaders HouseExpo floor plans. Each value keeps where it
// starts (byte offset, line, column), so a caller can name where a value is wrong, not only where
// the syntax is; syntax errors read "WHERE:LINE:COLUMN: what (invalid JSON at byte N)". Nesting is
// bounded, so a hostile file cannot exhaust the stack. Not for the engine: it allocates freely.
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae::files {

class JsonValue {
 public:
  enum class Type { null, boolean, number, string, array, object };

  Type type() const { return type_; }
  bool is_object() const { return type_ == Type::object; }
  bool is_array() const { return type_ == Type::array; }
  bool is_number() const { return type_ == Type::number; }
  bool is_string() const { return type_ == Type::string; }
  bool is_boolean() const { return type_ == Type::boolean; }

  // Member of an object, or nullptr (also when this is not an object).
  const JsonValue* find(const std::string& key) const;
  // Number at `key`, or `fallback` when missing or not a number.
  double number(const std::string& key, double fallback) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  bool boolean(const std::string& key, bool fallback) const;

  double as_number() const { return number_; }
  bool as_boolean() const { return boolean_; }
  const std::string& as_string() const { return string_; }
  const std::vector<JsonValue>& items() const { return items_; }
  // Members in file order (keys may repeat unless the options refuse it; find() returns the
  // last one).
  const std::vector<std::pair<std::string, JsonValue>>& members() const { return members_; }
  // Where the value starts in the text: byte offset, line and column (both from 1).
  std::size_t offset() const { return offset_; }
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }

 private:
  friend class JsonParser;
  Type type_ = Type::null;
  bool boolean_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<JsonValue> items_;
  std::vector<std::pair<std::string, JsonValue>> members_;
  std::size_t offset_ = 0, line_ = 1, column_ = 1;
};

struct JsonReadOptions {
  // A key twice in one object is an error (file formats where a repeat would hide a typo).
  bool refuse_duplicate_keys = false;
};

// Parses the whole of `text` (one value, optional surrounding white space). `where` prefixes
// error messages, e.g. "results.jsonl line 12".
Status parse_json(const std::string& text, JsonValue& out, const std::string& where,
                  const JsonReadOptions& options = JsonReadOptions{});
// Reads and parses a file.
Status read_json_file(const std::string& path, JsonValue& out);

}  // namespace sae::files
