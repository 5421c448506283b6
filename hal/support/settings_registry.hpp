#pragma once
// Settings by key. Each options struct declares its keys beside its fields, with their units and
// ranges, in a `declare_settings(SettingsScope)` next to its validate() (as a nav2 plugin declares
// its parameters under its own namespace; hal/support/settings_scope.hpp); whoever holds a set of
// options builds a registry over them, applies `key = value` text from the command line and
// configuration files alike, and writes them back as text that reads back to the same bits.
// Start-up only: it allocates.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/settings_scope.hpp"
#include "hal/support/status.hpp"

namespace sae {

class SettingsRegistry : private SettingsVisitor {
 public:
  SettingsScope root() { return SettingsScope(*this); }

  // One setting: the value is parsed by the field's kind (hal/support/number_text.hpp) and stored;
  // errors name `where` ("file.conf:3", "--set k=v"), the key and what was expected. Ranges are
  // the options' validate()'s to check (hal/support/declared_ranges.hpp).
  Status apply(const std::string& key, const std::string& value, const std::string& where) const;
  bool contains(const std::string& key) const;
  // "real", "count", "integer", "flag", "choice", "renamed", or "" for an unknown key.
  const char* kind_of(const std::string& key) const;
  // Empty, or the first renamed key whose new key is not declared (a programming error).
  std::string missing_rename_target() const;
  // Every key in declaration order, one "key = value" line each (the unit as a comment), each
  // number in the shortest form that reads back to the same bits: a configuration file.
  std::string text() const;
  std::size_t size() const { return entries_.size(); }
  // A renamed key then sets its new key instead of being refused: for records written before the
  // rename (a replay log's configuration), never for what a user types.
  void follow_renamed_keys() { follow_renamed_ = true; }
  // Empty, or the first key declared twice (a programming error that tests look for).
  const std::string& duplicate_key() const { return duplicate_key_; }

 private:
  void real(const char* prefix, const char* name, double& field, const char* unit,
            const Range& range) override;
  void count(const char* prefix, const char* name, std::size_t& field, const char* unit,
             const Range& range) override;
  void integer(const char* prefix, const char* name, std::int32_t& field, const char* unit,
               const Range& range) override;
  void flag(const char* prefix, const char* name, bool& field) override;
  void choice(const char* prefix, const char* name, std::int32_t& field, const char* const* names,
              std::size_t name_count) override;
  void renamed(const char* prefix, const char* old_name, const char* new_key) override;

  enum class Kind { real, count, integer, flag, choice, renamed };
  struct Entry {
    std::string key;
    Kind kind;
    void* field;
    std::string unit;                    // for `renamed`: the new key
    const char* const* names = nullptr;  // for `choice`
    std::size_t name_count = 0;
  };
  void add(Entry entry);
  const Entry* find(const std::string& key) const;

  std::vector<Entry> entries_;
  std::string duplicate_key_;
  bool follow_renamed_ = false;
};

// Every key `options.declare_settings` declares with its value, as SettingsRegistry::text() writes
// them (a configuration file that reads back to the same options).
template <class Options>
std::string settings_text(Options options) {
  SettingsRegistry registry;
  options.declare_settings(registry.root());  // binds the copy: the text reads, it never writes
  return registry.text();
}

}  // namespace sae
