#pragma once
// Settings by key. Each options struct declares its keys beside its fields, with their units, in
// a `declare_settings(SettingsScope)` next to its validate() (as a nav2 plugin declares its
// parameters under its own namespace); whoever holds a set of options builds a registry over
// them, applies `key = value` text from the command line and configuration files alike, and
// writes them back as text that reads back to the same bits. Start-up only: it allocates.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae {

class SettingsRegistry;

// Where a struct's keys go: "map." for the occupancy grid's, "" at the top.
class SettingsScope {
 public:
  SettingsScope(SettingsRegistry& registry, std::string prefix)
      : registry_(&registry), prefix_(std::move(prefix)) {}

  // The keys of a struct inside this one: scope("kidnap") declares "kidnap.<name>".
  SettingsScope scope(const char* name) const;

  void real(const char* name, double& field, const char* unit);
  void count(const char* name, std::size_t& field, const char* unit);
  void integer(const char* name, std::int32_t& field, const char* unit);
  void flag(const char* name, bool& field);
  // One of `names` (or its index), stored as the index: `names` must outlive the registry.
  void choice(const char* name, std::int32_t& field, const char* const* names,
              std::size_t name_count);
  // A key that was renamed: a setting of the old name is refused, naming the new key.
  void renamed(const char* old_name, const char* new_key);

 private:
  std::string key(const char* name) const { return prefix_ + name; }
  SettingsRegistry* registry_;
  std::string prefix_;
};

class SettingsRegistry {
 public:
  SettingsScope root() { return SettingsScope(*this, ""); }

  // One setting: the value is parsed by the field's kind (hal/support/number_text.hpp) and stored;
  // errors name `where` ("file.conf:3", "--set k=v"), the key and what was expected. Ranges are
  // the options' validate()'s to check.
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
  friend class SettingsScope;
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

}  // namespace sae
