#pragma once
// Numbers written as text (settings, configuration files, map YAML, graph files, JSON, device
// attributes): one parser for the whole project, so that every reader takes and refuses the same
// forms. std::from_chars and std::to_chars, which are exact and do not read the C locale (strtod
// under a locale with a decimal comma reads "0.05" as 0 and says nothing).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace sae {

// A finite decimal number, the whole text: "-1.5", "2e-3", "10", ".5". Refused: empty text,
// blanks, a leading '+', hexadecimal, "inf", "nan", a value beyond the range of double (either
// way), anything after the number. `value` is left alone when refused.
bool parse_real(std::string_view text, double& value);
// Decimal digits only (no sign, no blank: " -5" is not 2^64 - 5), within std::size_t.
bool parse_count(std::string_view text, std::size_t& value);
// An optional '-' then decimal digits, within [lo, hi].
bool parse_integer(std::string_view text, std::int64_t& value, std::int64_t lo = INT64_MIN,
                   std::int64_t hi = INT64_MAX);
// "true" or "1", "false" or "0".
bool parse_flag(std::string_view text, bool& value);

// The shortest text that parse_real() reads back as the same double ("0.05", "2e+06", "-0").
std::string format_real(double value);

}  // namespace sae
