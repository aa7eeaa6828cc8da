// A ROS map (map.yaml + its PGM) as `eval` and `merge` read one: read_cell_map(). One input is
// the YAML then the PGM, split by fuzz/input_parts.h (`\` then any
// other byte ends the YAML); the YAML names the PGM `m.pgm`.
#include "fuzz/input_parts.h"

#include "fuzz/fuzz_common.h"
#include "stereomap/io/eval_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  fuzz::InputParts in(data, size);
  const std::string yaml = in.next();
  const std::string pgm = in.rest();
  const auto yaml_path = fuzz::write_scratch("map/m.yaml", yaml);
  fuzz::write_scratch("map/m.pgm", pgm);
  auto map = io::read_cell_map(yaml_path);
  fuzz::check_one_line(map.status());
  return 0;
}
