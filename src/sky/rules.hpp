#pragma once
// What the two files of the sky module share: the angle units and the range-table row by which
// Array and Target check their plain numeric fields (one line per field: key, member, range).
#include <numbers>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "pupilxt/io.hpp"

namespace pupilxt::sky {

constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
constexpr double kRadiansPerHour = std::numbers::pi / 12.0;  // of hour angle or right ascension

template <class Owner>
struct RangeRule {
  const char* key;
  double Owner::*member;
  double lo, hi;
  bool lo_open, hi_open;
  const char* unit;

  std::string accepted() const {
    std::ostringstream s;
    s << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]") << unit;
    return s.str();
  }
  // NaN is outside every range.
  bool holds(double value) const { return (lo_open ? value > lo : value >= lo) && (hi_open ? value < hi : value <= hi); }
  void check(const Owner& owner, const std::string& prefix) const {
    if (!holds(owner.*member)) throw InputError(prefix + key, "out of range", accepted());
  }
  void read(Owner& owner, const nlohmann::json& value, const std::string& prefix) const {
    owner.*member = real_from_json(value, prefix + key, accepted());
  }
};

// The rule for `key` in `table`, or nullptr.
template <class Owner, std::size_t N>
const RangeRule<Owner>* find_rule(const RangeRule<Owner> (&table)[N], const std::string& key) {
  for (const RangeRule<Owner>& rule : table)
    if (key == rule.key) return &rule;
  return nullptr;
}

inline std::string text_from_json(const nlohmann::json& value, const std::string& field) {
  if (!value.is_string()) throw InputError(field, "must be a string", "text");
  return value.get<std::string>();
}

}  // namespace pupilxt::sky
