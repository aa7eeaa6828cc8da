#pragma once
// The values a numeric setting may take, and the one message for a value outside them:
//   matcher.sgm.p1 = 300: must be in [1, 255]
// Used by the configuration's declarations (pipeline/config.cpp), which check every key a file
// gives against its range and print the range in docs/configuration.md's table, and by the
// stages' own validate() functions.

#include <cmath>
#include <concepts>
#include <limits>
#include <string>
#include <string_view>

#include "stereomap/core/number_text.h"
#include "stereomap/core/status.h"

namespace stereomap {

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< lo itself is outside
  bool hi_open = false;

  /// False for the whole line (any finite value).
  [[nodiscard]] bool bounded() const { return std::isfinite(lo) || std::isfinite(hi); }
  [[nodiscard]] bool contains(double v) const {
    if (std::isnan(v)) return false;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  /// "[1, 255]", "(0, 1e6]", "[0, 1e9)", "> 0", ">= 0"; "" when unbounded.
  [[nodiscard]] std::string text() const {
    // Appended, not `"(" + std::string`: GCC 12 warns (-Wrestrict) on a literal + string.
    std::string t;
    if (!std::isfinite(hi)) {
      if (std::isfinite(lo)) t.append(lo_open ? "> " : ">= ").append(bound_text(lo));
      return t;
    }
    if (!std::isfinite(lo)) return t.append(hi_open ? "< " : "<= ").append(bound_text(hi));
    t.append(lo_open ? "(" : "[").append(bound_text(lo)).append(", ").append(bound_text(hi));
    return t.append(hi_open ? ")" : "]");
  }

  /// A bound as the docs write it: whole numbers below a million in full ("65535"), powers of
  /// ten from a million on as "1e6", anything else in its shortest exact form.
  static std::string bound_text(double v) {
    if (v == std::round(v) && std::abs(v) < 1e6) return std::to_string(static_cast<long long>(v));
    const double e = std::round(std::log10(std::abs(v)));
    if (v > 0 && std::pow(10.0, e) == v) return "1e" + std::to_string(static_cast<int>(e));
    return exact_number_text(v);
  }
};

constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
/// (lo, hi]
constexpr Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
/// [lo, hi)
constexpr Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
constexpr Range open(double lo, double hi) { return {lo, hi, true, true}; }
constexpr Range at_least(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), false, false};
}
constexpr Range above(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), true, false};
}

/// "KEY = V: must be in R" when v is outside r, V exactly as read ("0.30000000000000004").
inline Status check_in(std::string_view key, double v, const Range& r) {
  if (r.contains(v)) return Status::ok();
  return Status::error(std::string(key) + " = " + exact_number_text(v) + ": must be " +
                       (std::isfinite(r.lo) && std::isfinite(r.hi) ? "in " : "") + r.text());
}
/// The same for a whole number, written in full ("200000", not "2e+05").
template <std::integral I>
Status check_in(std::string_view key, I v, const Range& r) {
  if (r.contains(static_cast<double>(v))) return Status::ok();
  return Status::error(std::string(key) + " = " + std::to_string(v) + ": must be " +
                       (std::isfinite(r.lo) && std::isfinite(r.hi) ? "in " : "") + r.text());
}

}  // namespace stereomap
