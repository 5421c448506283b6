#include "platform/files/json_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "hal/support/number_text.hpp"

namespace sae::files {

const JsonValue* JsonValue::find(const std::string& key) const {
  if (type_ != Type::object) return nullptr;
  for (auto it = members_.rbegin(); it != members_.rend(); ++it)
    if (it->first == key) return &it->second;
  return nullptr;
}

double JsonValue::number(const std::string& key, double fallback) const {
  const JsonValue* v = find(key);
  return v != nullptr && v->is_number() ? v->number_ : fallback;
}

std::string JsonValue::string(const std::string& key, const std::string& fallback) const {
  const JsonValue* v = find(key);
  return v != nullptr && v->is_string() ? v->string_ : fallback;
}

bool JsonValue::boolean(const std::string& key, bool fallback) const {
  const JsonValue* v = find(key);
  return v != nullptr && v->is_boolean() ? v->boolean_ : fallback;
}

class JsonParser {
 public:
  JsonParser(const std::string& text, const std::string& where, const JsonReadOptions& options)
      : text_(text), where_(where), options_(options) {}

  Status parse(JsonValue& out) {
    skip_space();
    if (!value(out, 0)) return error_;
    skip_space();
    if (pos_ != text_.size()) return fail("unexpected trailing characters after the value");
    return Status::ok();
  }

 private:
  static constexpr int kMaxDepth = 64;

  bool fail_bool(const std::string& what) {
    error_ = fail(what);
    return false;
  }
  Status fail(const std::string& what) const {
    std::ostringstream m;
    m << where_ << ":" << line_ << ":" << column() << ": " << what << " (invalid JSON at byte "
      << pos_ << ")";
    return Status::error(m.str());
  }
  // Lines are counted here alone: white space is the only place a newline may stand (a string
  // refuses control characters).
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r')) {
      if (text_[pos_] == '\n') {
        ++line_;
        line_start_ = pos_ + 1;
      }
      ++pos_;
    }
  }
  std::size_t column() const { return pos_ - line_start_ + 1; }
  bool literal(const char* word) {
    std::size_t n = 0;
    while (word[n] != '\0') ++n;
    if (text_.compare(pos_, n, word) != 0) return false;
    pos_ += n;
    return true;
  }
  bool value(JsonValue& out, int depth) {
    if (depth > kMaxDepth) return fail_bool("nesting deeper than 64 levels");
    out.offset_ = pos_;
    out.line_ = line_;
    out.column_ = column();
    if (pos_ >= text_.size()) return fail_bool("unexpected end of input");
    const char c = text_[pos_];
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      out.type_ = JsonValue::Type::string;
      return string(out.string_);
    }
    if (c == 't' && literal("true")) {
      out.type_ = JsonValue::Type::boolean;
      out.boolean_ = true;
      return true;
    }
    if (c == 'f' && literal("false")) {
      out.type_ = JsonValue::Type::boolean;
      out.boolean_ = false;
      return true;
    }
    if (c == 'n' && literal("null")) {
      out.type_ = JsonValue::Type::null;
      return true;
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number(out);
    return fail_bool(std::string("unexpected character '") + c + "'");
  }
  bool number(JsonValue& out) {
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t from = pos_;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
      return pos_ > from;
    };
    if (text_[pos_] == '-') ++pos_;
    // No leading zeros (RFC 8259): after a 0 the integer part ends.
    if (pos_ < text_.size() && text_[pos_] == '0')
      ++pos_;
    else if (!digits())
      return fail_bool("malformed number: digits expected");
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      if (!digits()) return fail_bool("malformed number: digit expected after '.'");
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      if (!digits()) return fail_bool("malformed number: exponent digits expected");
    }
    const std::string token = text_.substr(start, pos_ - start);
    double v = 0.0;
    if (!parse_real(token, v)) return fail_bool("number '" + token + "' is out of range");
    out.type_ = JsonValue::Type::number;
    out.number_ = v;
    return true;
  }
  static void append_utf8(std::string& s, unsigned code) {
    if (code < 0x80) {
      s += static_cast<char>(code);
    } else if (code < 0x800) {
      s += static_cast<char>(0xC0 | (code >> 6));
      s += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      s += static_cast<char>(0xE0 | (code >> 12));
      s += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      s += static_cast<char>(0x80 | (code & 0x3F));
    }
  }
  bool string(std::string& out) {
    ++pos_;  // opening quote
    out.clear();
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (static_cast<unsigned char>(c) < 0x20) return fail_bool("control character in a string");
      ++pos_;
      if (c == '"') return true;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) break;
      const char e = text_[pos_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out += e;
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          if (pos_ + 4 > text_.size()) return fail_bool("\\u needs four hex digits");
          unsigned code = 0;
          for (int k = 0; k < 4; ++k) {
            const char h = text_[pos_++];
            code <<= 4;
            if (h >= '0' && h <= '9') {
              code |= static_cast<unsigned>(h - '0');
            } else if (h >= 'a' && h <= 'f') {
              code |= static_cast<unsigned>(h - 'a' + 10);
            } else if (h >= 'A' && h <= 'F') {
              code |= static_cast<unsigned>(h - 'A' + 10);
            } else {
              return fail_bool("\\u needs four hex digits");
            }
          }
          append_utf8(out, code);
          break;
        }
        default:
          return fail_bool(std::string("unknown escape '\\") + e + "'");
      }
    }
    return fail_bool("unterminated string");
  }
  // The elements of an array or the members of an object, after its opening bracket: each read
  // by `element`, separated by ',' up to `close`; `kind` ("array") names it in messages.
  template <class Element>
  bool elements(char close, const char* kind, const Element& element) {
    ++pos_;
    skip_space();
    if (pos_ < text_.size() && text_[pos_] == close) {
      ++pos_;
      return true;
    }
    for (;;) {
      skip_space();
      if (!element()) return false;
      skip_space();
      if (pos_ >= text_.size()) return fail_bool(std::string("unterminated ") + kind);
      if (text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (text_[pos_] == close) {
        ++pos_;
        return true;
      }
      return fail_bool(std::string("expected ',' or '") + close + "' in an " + kind);
    }
  }
  bool array(JsonValue& out, int depth) {
    out.type_ = JsonValue::Type::array;
    return elements(']', "array", [&] {
      out.items_.emplace_back();
      return value(out.items_.back(), depth + 1);
    });
  }
  bool object(JsonValue& out, int depth) {
    out.type_ = JsonValue::Type::object;
    return elements('}', "object", [&] {
      if (pos_ >= text_.size() || text_[pos_] != '"') return fail_bool("expected a member name");
      std::string key;
      if (!string(key)) return false;
      skip_space();
      if (options_.refuse_duplicate_keys) {
        for (const auto& member : out.members_)
          if (member.first == key) return fail_bool("duplicate key \"" + key + "\"");
      }
      if (pos_ >= text_.size() || text_[pos_] != ':') return fail_bool("expected ':'");
      ++pos_;
      skip_space();
      out.members_.emplace_back(std::move(key), JsonValue());
      return value(out.members_.back().second, depth + 1);
    });
  }

  const std::string& text_;
  const std::string& where_;
  JsonReadOptions options_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1, line_start_ = 0;
  Status error_;
};

Status parse_json(const std::string& text, JsonValue& out, const std::string& where,
                  const JsonReadOptions& options) {
  out = JsonValue();
  JsonParser parser(text, where, options);
  return parser.parse(out);
}

Status read_json_file(const std::string& path, JsonValue& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::error(path + ": read error");
  return parse_json(text.str(), out, path);
}

}  // namespace sae::files
