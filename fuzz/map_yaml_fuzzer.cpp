// A ROS map (map.yaml + its PGM) as `eval` and `merge` read one: read_cell_map(). One input is
// the YAML then the PGM, split by FuzzedDataProvider's escaped strings (`\` then any other byte
// ends the YAML); the YAML names the PGM `m.pgm`.
#include <fuzzer/FuzzedDataProvider.h>

#include "fuzz/fuzz_common.h"
#include "stereomap/io/eval_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  FuzzedDataProvider in(data, size);
  const std::string yaml = in.ConsumeRandomLengthString();
  const std::string pgm = in.ConsumeRemainingBytesAsString();
  const auto yaml_path = fuzz::write_scratch("map/m.yaml", yaml);
  fuzz::write_scratch("map/m.pgm", pgm);
  auto map = io::read_cell_map(yaml_path);
  fuzz::check_one_line(map.status());
  return 0;
}
