#pragma once
// A small strict JSON reader for the tools (summary.json, results.jsonl): objects, arrays,
// numbers, strings, true/false/null. Errors name the byte offset, line and column. Nesting is
// bounded, so a hostile file cannot exhaust the stack. Not for the engine: it allocates freely.
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hal/core/status.hpp"

namespace sae::tools {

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
  // Members in file order (keys may repeat in a file; find() returns the last one).
  const std::vector<std::pair<std::string, JsonValue>>& members() const { return members_; }

 private:
  friend class JsonParser;
  Type type_ = Type::null;
  bool boolean_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<JsonValue> items_;
  std::vector<std::pair<std::string, JsonValue>> members_;
};

// Parses the whole of `text` (one value, optional surrounding white space). `where` prefixes
// error messages, e.g. "results.jsonl line 12".
Status parse_json(const std::string& text, JsonValue& out, const std::string& where);
// Reads and parses a file.
Status read_json_file(const std::string& path, JsonValue& out);

}  // namespace sae::tools
