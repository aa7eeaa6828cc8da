// gt/doorways.csv (read_doorways: `eval`). Only the reading: the work a doorway's length buys
// at evaluation is bounded elsewhere (issue 16).
#include "fuzz/fuzz_common.h"
#include "stereomap/io/eval_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("doorways.csv", fuzz::as_text(data, size));
  auto doorways = io::read_doorways(path);
  fuzz::check_one_line(doorways.status());
  return 0;
}
