#pragma once
// Result of start-up, configuration and file operations. Carries a message that names what is
// wrong and where. Not used on the tick path (its message may allocate); tick-path outcomes are
// enums.
#include <string>
#include <utility>

namespace sae {

class Status {
 public:
  Status() = default;
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(std::move(message)); }

  bool is_ok() const { return !failed_; }
  explicit operator bool() const { return is_ok(); }
  const std::string& message() const { return message_; }

  // Prefixes the message with context ("while loading world.yaml: ...").
  Status with_context(const std::string& context) const {
    if (is_ok()) return *this;
    return Status(context + ": " + message_);
  }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

// Collects validation problems of an options struct so that validate() can report all of them
// at once, each naming the field, its value, the unit and the allowed range.
class ValidationReport {
 public:
  explicit ValidationReport(std::string module) : module_(std::move(module)) {}

  void require(bool condition, const std::string& problem) {
    if (!condition) {
      if (!problems_.empty()) problems_ += "; ";
      problems_ += problem;
    }
  }
  // How a check writes the numbers it names: as reals (0.005, 1e+06) or as whole numbers, for
  // counts (1000000).
  enum class Numbers { real, whole };
  // Checks lo <= value <= hi (both inclusive) and finite, and names the field and the unit.
  void require_range(const char* field, double value, double lo, double hi, const char* unit,
                     Numbers numbers = Numbers::real);
  // Checks value >= lo and finite.
  void require_at_least(const char* field, double value, double lo, const char* unit,
                        Numbers numbers = Numbers::real);
  // Checks value > 0 and finite.
  void require_positive(const char* field, double value, const char* unit,
                        Numbers numbers = Numbers::real);

  Status status() const {
    if (problems_.empty()) return Status::ok();
    return Status::error(module_ + " options invalid: " + problems_);
  }

 private:
  std::string module_;
  std::string problems_;
};

}  // namespace sae
