// A run's map.cd (read_plane_data: `eval`, `merge`, `planes`), and its #free lines
// (parse_cd_free_line: the overlay's misses, which format_cd_free_line must write back to the
// same cells).
#include <algorithm>
#include <string>
#include <string_view>

#include "fuzz/fuzz_common.h"
#include "stereomap/io/plane_data.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const std::string_view text = fuzz::as_text(data, size);
  const auto path = fuzz::write_scratch("map.cd", text);
  auto cd = io::read_plane_data(path);
  fuzz::check_one_line(cd.status());
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t eol = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, eol - at);
    at = eol + 1;
    if (!line.starts_with("#free")) continue;
    auto cells = io::parse_cd_free_line(line);
    fuzz::check_one_line(cells.status());
    // The round trip on lines of up to 2^16 cells: sorting millions per mutant (the reader allows
    // 2^22) would make the harness slow, and the property is the same.
    if (!cells || cells->size() > (1u << 16)) continue;
    std::string again = io::format_cd_free_line(*cells);
    again.pop_back();  // its '\n'
    auto back = io::parse_cd_free_line(again);
    if (!back || *back != *cells) fuzz::broken("#free line: format_cd_free_line does not read back");
  }
  return 0;
}
