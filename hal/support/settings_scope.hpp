#pragma once
// How an options struct states its keys: each struct's `declare_settings(SettingsScope)` names,
// beside its fields, every key with its unit and, for a number, the range its validate() accepts.
// One declaration serves every reader of it: the settings registry
// (hal/support/settings_registry.hpp) binds the keys to set and list them; the range check
// (hal/support/declared_ranges.hpp) reads the declared ranges inside validate(). A scope holds no
// heap memory, so the range check allocates nothing while every value is inside its range.
#include <cstddef>
#include <cstdint>
#include <limits>

namespace sae {

// What validate() accepts of a number setting: anything (what is not checked, or is checked by
// validate() itself beside other fields), a finite value within [min, max] (both inclusive), one
// of at least `min`, or one above zero. Only validate() checks: setting a value does not, as a
// file may set two related keys in either order.
class Range {
 public:
  constexpr Range(double min, double max) : kind_(Kind::within), min_(min), max_(max) {}
  static constexpr Range any() { return Range(Kind::any, 0.0); }
  static constexpr Range positive() { return Range(Kind::positive, 0.0); }
  static constexpr Range at_least(double min) { return Range(Kind::at_least, min); }

  bool checked() const { return kind_ != Kind::any; }
  bool is_positive() const { return kind_ == Kind::positive; }
  bool is_at_least() const { return kind_ == Kind::at_least; }
  double min() const { return min_; }
  double max() const { return max_; }
  // Inside the range (and finite, for a checked one).
  bool contains(double value) const;

 private:
  enum class Kind { any, within, at_least, positive };
  constexpr Range(Kind kind, double min)
      : kind_(kind), min_(min), max_(std::numeric_limits<double>::max()) {}
  Kind kind_;
  double min_;
  double max_;
};

// What one reader does with each declared key: `prefix` ("map.", "" at the top) and `name` make
// the key as typed.
class SettingsVisitor {
 public:
  virtual ~SettingsVisitor() = default;
  virtual void real(const char* prefix, const char* name, double& field, const char* unit,
                    const Range& range) = 0;
  virtual void count(const char* prefix, const char* name, std::size_t& field, const char* unit,
                     const Range& range) = 0;
  virtual void integer(const char* prefix, const char* name, std::int32_t& field, const char* unit,
                       const Range& range) = 0;
  virtual void flag(const char* prefix, const char* name, bool& field) = 0;
  virtual void choice(const char* prefix, const char* name, std::int32_t& field,
                      const char* const* names, std::size_t name_count) = 0;
  virtual void renamed(const char* prefix, const char* old_name, const char* new_key) = 0;
};

// Where a struct's keys go: "map." for the occupancy grid's, "" at the top.
class SettingsScope {
 public:
  // Longer key prefixes than this are a programming error (scope() aborts on one, so the first
  // test that declares it finds it); today's longest, "sim.faults.depth_max_range.", has 27.
  static constexpr std::size_t kMaxPrefixLength = 63;

  explicit SettingsScope(SettingsVisitor& visitor) : visitor_(&visitor) {}

  // The keys of a struct inside this one: scope("kidnap") declares "kidnap.<name>".
  SettingsScope scope(const char* name) const;

  // A number key; `range` is what validate() accepts of it.
  void real(const char* name, double& field, const char* unit, Range range = Range::any()) const {
    visitor_->real(prefix_, name, field, unit, range);
  }
  void count(const char* name, std::size_t& field, const char* unit,
             Range range = Range::any()) const {
    visitor_->count(prefix_, name, field, unit, range);
  }
  void integer(const char* name, std::int32_t& field, const char* unit,
               Range range = Range::any()) const {
    visitor_->integer(prefix_, name, field, unit, range);
  }
  void flag(const char* name, bool& field) const { visitor_->flag(prefix_, name, field); }
  // One of `names` (or its index), stored as the index: `names` must outlive the registry.
  void choice(const char* name, std::int32_t& field, const char* const* names,
              std::size_t name_count) const {
    visitor_->choice(prefix_, name, field, names, name_count);
  }
  // A key that was renamed: a setting of the old name is refused, naming the new key.
  void renamed(const char* old_name, const char* new_key) const {
    visitor_->renamed(prefix_, old_name, new_key);
  }

 private:
  SettingsVisitor* visitor_;
  char prefix_[kMaxPrefixLength + 1] = {};
};

}  // namespace sae
