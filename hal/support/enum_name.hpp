#pragma once
// An enum's names as one table: `to_string` returns enum_name(value, {"a", "b", ...}) with the
// names in the enum's declaration order, so that each name sits at its enumerator's index and the
// name of a value is one bounds-checked load instead of a switch written out again per enum.
// The enums it serves number their enumerators 0, 1, ... in order; an enumerator added without
// its name reads as `unknown`, which the summaries and traces print, so a missing name shows.
#include <cstddef>
#include <type_traits>

namespace sae {

// The name at `value`'s index in `names`; `unknown` for a value no enumerator has, as a cast from
// a corrupt log or a wrong byte can make.
template <class Enum, std::size_t N>
constexpr const char* enum_name(Enum value, const char* const (&names)[N],
                                const char* unknown = "?") {
  static_assert(std::is_enum_v<Enum>, "enum_name names the values of an enum");
  using Unsigned = std::make_unsigned_t<std::underlying_type_t<Enum>>;
  const auto index = static_cast<Unsigned>(value);
  return index < N ? names[index] : unknown;
}

}  // namespace sae
