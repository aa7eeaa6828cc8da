#pragma once
// Numbers as error messages show them. number_text: the shortest default stream form ("0.25",
// "5000", "1e+06", six significant digits), for values the user wrote and figures we derived.
// exact_number_text: the shortest form that reads back as the same double ("4294967295"), for
// quoting a value that is out of range, where six digits would hide what was read.

#include <charconv>
#include <sstream>
#include <string>

namespace stereomap {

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
