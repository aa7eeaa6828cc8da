// A run's sonar record .sd (read_sonar_data: `eval`, `merge`).
#include "fuzz/fuzz_common.h"
#include "stereomap/io/sonar_data.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("map.sd", fuzz::as_text(data, size));
  auto sd = io::read_sonar_data(path);
  fuzz::check_one_line(sd.status());
  return 0;
}
