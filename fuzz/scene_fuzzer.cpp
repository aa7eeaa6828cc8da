// The simulator's scene JSON (`simulate --scene`): load_scene(), as the CLI calls it.
#include "fuzz/fuzz_common.h"
#include "stereomap/sim/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("scene.json", fuzz::as_text(data, size));
  auto scene = sim::load_scene(path);
  fuzz::check_one_line(scene.status());
  return 0;
}
