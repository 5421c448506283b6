#include "hal/support/number_text.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace sae {

bool parse_real(std::string_view text, double& value) {
  if (text.empty() || text.front() == '+') return false;
  // from_chars takes "inf" and "nan" (refused below) and, in the general format, no "0x".
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, v, std::chars_format::general);
  if (error != std::errc() || stop != end || !std::isfinite(v)) return false;
  value = v;
  return true;
}

bool parse_count(std::string_view text, std::size_t& value) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string_view::npos) return false;
  std::size_t v = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, v, 10);
  if (error != std::errc() || stop != end) return false;
  value = v;
  return true;
}

bool parse_integer(std::string_view text, std::int64_t& value, std::int64_t lo, std::int64_t hi) {
  const std::string_view digits = !text.empty() && text.front() == '-' ? text.substr(1) : text;
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string_view::npos)
    return false;
  std::int64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, v, 10);
  if (error != std::errc() || stop != end || v < lo || v > hi) return false;
  value = v;
  return true;
}

bool parse_flag(std::string_view text, bool& value) {
  if (text == "true" || text == "1") {
    value = true;
    return true;
  }
  if (text == "false" || text == "0") {
    value = false;
    return true;
  }
  return false;
}

std::string format_real(double value) {
  char buffer[32];  // the shortest form of any double has at most 24 characters
  const auto [stop, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (error != std::errc()) return "nan";
  return std::string(buffer, stop);
}

}  // namespace sae
