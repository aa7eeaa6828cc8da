#pragma once
// Numbers as error messages show them: the shortest default stream form ("0.25", "5000",
// "1e+06"), so that a message quotes a value the way the user wrote it.

#include <sstream>
#include <string>

namespace stereomap {

inline std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace stereomap
