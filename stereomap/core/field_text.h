#pragma once
// Text from a user's file as an error message quotes it. The CLI prints a failed Status as one
// line, so a quoted field must not bring its own line breaks or control bytes with it.

#include <cstdio>
#include <string>
#include <string_view>

namespace stereomap {

/// `s` with control bytes escaped (`\r`, `\n`, `\t`, `\xNN`) and cut to `max_bytes` ("..." then
/// marks the cut), so that a message quoting it stays one readable line.
inline std::string field_text(std::string_view s, std::size_t max_bytes = 64) {
  std::string out;
  const std::size_t n = s.size() < max_bytes ? s.size() : max_bytes;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == '\r') {
      out += "\\r";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (n < s.size()) out += "...";
  return out;
}

}  // namespace stereomap
