#include "hal/support/settings_registry.hpp"

#include "hal/support/enum_name.hpp"
#include "hal/support/number_text.hpp"

namespace sae {

void SettingsRegistry::real(const char* prefix, const char* name, double& field, const char* unit,
                            const Range&) {
  add({std::string(prefix) + name, Kind::real, &field, unit});
}
void SettingsRegistry::count(const char* prefix, const char* name, std::size_t& field,
                             const char* unit, const Range&) {
  add({std::string(prefix) + name, Kind::count, &field, unit});
}
void SettingsRegistry::integer(const char* prefix, const char* name, std::int32_t& field,
                               const char* unit, const Range&) {
  add({std::string(prefix) + name, Kind::integer, &field, unit});
}
void SettingsRegistry::flag(const char* prefix, const char* name, bool& field) {
  add({std::string(prefix) + name, Kind::flag, &field, ""});
}
void SettingsRegistry::choice(const char* prefix, const char* name, std::int32_t& field,
                              const char* const* names, std::size_t name_count) {
  add({std::string(prefix) + name, Kind::choice, &field, "", names, name_count});
}
void SettingsRegistry::renamed(const char* prefix, const char* old_name, const char* new_key) {
  add({std::string(prefix) + old_name, Kind::renamed, nullptr, new_key});
}

void SettingsRegistry::add(Entry entry) {
  if (duplicate_key_.empty() && find(entry.key) != nullptr) duplicate_key_ = entry.key;
  entries_.push_back(std::move(entry));
}

const SettingsRegistry::Entry* SettingsRegistry::find(const std::string& key) const {
  for (const Entry& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}

std::string SettingsRegistry::missing_rename_target() const {
  for (const Entry& e : entries_)
    if (e.kind == Kind::renamed && !contains(e.unit)) return e.key;
  return "";
}

const char* SettingsRegistry::kind_of(const std::string& key) const {
  const Entry* e = find(key);
  if (e == nullptr) return "";
  return enum_name(e->kind, {"real", "count", "integer", "flag", "choice", "renamed"}, "");
}

bool SettingsRegistry::contains(const std::string& key) const {
  const Entry* e = find(key);
  return e != nullptr && e->kind != Kind::renamed;
}

Status SettingsRegistry::apply(const std::string& key, const std::string& value,
                               const std::string& where) const {
  const Entry* e = find(key);
  if (e == nullptr)
    return Status::error(where + ": unknown setting '" + key +
                         "' (sae-sim --list-settings lists them)");
  const auto refuse = [&](const char* expected) {
    return Status::error(where + ": value '" + value + "' for " + key + " is not " + expected);
  };
  switch (e->kind) {
    case Kind::real:
      if (!parse_real(value, *static_cast<double*>(e->field))) return refuse("a finite number");
      break;
    case Kind::count:
      if (!parse_count(value, *static_cast<std::size_t*>(e->field)))
        return refuse("a non-negative whole number");
      break;
    case Kind::integer: {
      std::int64_t v = 0;
      if (!parse_integer(value, v, INT32_MIN, INT32_MAX)) return refuse("a whole number");
      *static_cast<std::int32_t*>(e->field) = static_cast<std::int32_t>(v);
      break;
    }
    case Kind::flag:
      if (!parse_flag(value, *static_cast<bool*>(e->field))) return refuse("true or false");
      break;
    case Kind::choice: {
      std::int64_t index = -1;
      for (std::size_t n = 0; n < e->name_count; ++n)
        if (value == e->names[n]) index = static_cast<std::int64_t>(n);
      if (index < 0 &&
          !parse_integer(value, index, 0, static_cast<std::int64_t>(e->name_count) - 1)) {
        std::string expected = "one of";
        for (std::size_t n = 0; n < e->name_count; ++n)
          expected += std::string(n == 0 ? " " : ", ") + e->names[n];
        return refuse(expected.c_str());
      }
      *static_cast<std::int32_t*>(e->field) = static_cast<std::int32_t>(index);
      break;
    }
    case Kind::renamed:
      if (follow_renamed_) {
        // One step only: a rename's target is a declared key of another kind, never a rename.
        const Entry* target = find(e->unit);
        if (target != nullptr && target->kind != Kind::renamed) return apply(e->unit, value, where);
      }
      return Status::error(where + ": setting '" + key + "' is now '" + e->unit + "'");
  }
  return Status::ok();
}

std::string SettingsRegistry::text() const {
  std::string out;
  for (const Entry& e : entries_) {
    std::string value;
    switch (e.kind) {
      case Kind::real:
        value = format_real(*static_cast<const double*>(e.field));
        break;
      case Kind::count:
        value = std::to_string(*static_cast<const std::size_t*>(e.field));
        break;
      case Kind::integer:
        value = std::to_string(*static_cast<const std::int32_t*>(e.field));
        break;
      case Kind::flag:
        value = *static_cast<const bool*>(e.field) ? "true" : "false";
        break;
      case Kind::choice: {
        const std::int32_t index = *static_cast<const std::int32_t*>(e.field);
        value = index >= 0 && static_cast<std::size_t>(index) < e.name_count
                    ? e.names[index]
                    : std::to_string(index);
        break;
      }
      case Kind::renamed:
        continue;
    }
    out += e.key + " = " + value;
    if (!e.unit.empty()) out += "  # " + e.unit;
    out += '\n';
  }
  return out;
}

}  // namespace sae
