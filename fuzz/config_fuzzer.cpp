// The pipeline configuration YAML (`run --config`): load_config(), as the CLI calls it.
#include "fuzz/fuzz_common.h"
#include "stereomap/pipeline/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("config.yaml", fuzz::as_text(data, size));
  auto config = pipeline::load_config(path);
  fuzz::check_one_line(config.status());
  return 0;
}
