#pragma once
// Numbers as error messages show them. number_text: the shortest default stream form ("0.25",
// "5000", "1e+06", six significant digits), for values the user wrote and figures we derived.
// exact_number_text: the shortest form that reads back as the same double ("4294967295"), for
// quoting a value that is out of range, where six digits would hide what was read.
// And numbers as files give them: parse_number and parse_integer, the one reading of a number
// field (the CSV files, docs/formats.md#csv-files), locale-independent.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

namespace stereomap {

namespace detail {
// from_chars takes a '-' but not a '+'; "+-1" must stay refused.
inline std::string_view without_plus(std::string_view text) {
  if (text.size() > 1 && text[0] == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
  return text;
}
}  // namespace detail

/// Reads all of `text` as a finite decimal number: an optional sign, digits with an optional
/// point and exponent (`-12.5`, `+3`, `.5`, `1e3`). Blanks, "nan", "inf", hexadecimal and
/// trailing characters are refused (false, `out` unspecified).
inline bool parse_number(std::string_view text, double& out) {
  text = detail::without_plus(text);
  if (text.empty()) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size() && std::isfinite(out);
}

/// Reads all of `text` as a whole decimal number (optional sign, digits only) within int64.
inline bool parse_integer(std::string_view text, std::int64_t& out) {
  text = detail::without_plus(text);
  if (text.empty()) return false;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

inline std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

inline std::string exact_number_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace stereomap
