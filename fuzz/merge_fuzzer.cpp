// `merge` on hostile inputs: a run folder (its map.yaml and map.cd fuzzed, map.pgm fixed) and a
// map.yaml file (fuzzed, beside the same fixed PGM), split by fuzz/input_parts.h in
// that order; merge_maps() over both. Origins far apart buy a large union box:
// libFuzzer's -timeout and -malloc_limit_mb check that the span limit holds.
#include "fuzz/input_parts.h"

#include <filesystem>
#include <vector>

#include "fuzz/fuzz_common.h"
#include "fuzz/seed_files.h"
#include "stereomap/io/map_merge.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  fuzz::InputParts in(data, size);
  const std::string folder_yaml = in.next();
  const std::string folder_cd = in.next();
  const std::string file_yaml = in.rest();
  fuzz::write_scratch("a/map.yaml", folder_yaml);
  fuzz::write_scratch("a/map.pgm", fuzz::small_map_pgm());
  fuzz::write_scratch("a/map.cd", folder_cd);
  fuzz::write_scratch("b/map.pgm", fuzz::small_map_pgm());
  const std::vector<std::filesystem::path> inputs = {
      fuzz::scratch_dir() / "a", fuzz::write_scratch("b/map.yaml", file_yaml)};
  auto merged = io::merge_maps(inputs);
  fuzz::check_one_line(merged.status());
  return 0;
}
