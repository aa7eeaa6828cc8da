// A run's map.cd (read_plane_data: `eval`, `merge`, `planes`).
#include "fuzz/fuzz_common.h"
#include "stereomap/io/plane_data.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("map.cd", fuzz::as_text(data, size));
  auto cd = io::read_plane_data(path);
  fuzz::check_one_line(cd.status());
  return 0;
}
