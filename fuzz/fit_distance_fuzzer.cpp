// The samples CSV of `fit-distance`: read_distance_samples() then fit_distance(), as the CLI
// runs them.
#include "fuzz/fuzz_common.h"
#include "stereomap/io/distance_samples.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("samples.csv", fuzz::as_text(data, size));
  auto samples = io::read_distance_samples(path, 1.0);
  fuzz::check_one_line(samples.status());
  if (!samples) return 0;
  auto fit = mapping::fit_distance(*samples);
  fuzz::check_one_line(fit.status());
  return 0;
}
