// `eval`'s whole work on hostile ground truth: gt/visible.yaml, gt/doorways.csv and the run's
// map.yaml (split by fuzz/input_parts.h, the run's YAML is the rest) beside
// fixed small PGMs and a fixed gt/map.yaml; read_ground_truth(), read_cell_map() and, when both
// read, evaluate_map(). The numbers in them (origins, resolutions, doorway ends) are what buy
// work: libFuzzer's -timeout and -malloc_limit_mb are the checks that matter here.
#include "fuzz/input_parts.h"

#include "fuzz/fuzz_common.h"
#include "fuzz/seed_files.h"
#include "stereomap/io/eval_inputs.h"
#include "stereomap/mapping/map_metrics.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  fuzz::InputParts in(data, size);
  const std::string visible_yaml = in.next();
  const std::string doorways_csv = in.next();
  const std::string run_yaml = in.rest();
  fuzz::write_scratch("gt/map.yaml", fuzz::kMapYaml);
  fuzz::write_scratch("gt/map.pgm", fuzz::small_map_pgm());
  fuzz::write_scratch("gt/visible.pgm", fuzz::small_map_pgm());
  fuzz::write_scratch("gt/visible.yaml", visible_yaml);
  fuzz::write_scratch("gt/doorways.csv", doorways_csv);
  fuzz::write_scratch("run/map.pgm", fuzz::small_map_pgm());
  const auto run_path = fuzz::write_scratch("run/map.yaml", run_yaml);

  auto gt = io::read_ground_truth(fuzz::scratch_dir() / "gt");
  fuzz::check_one_line(gt.status());
  auto run = io::read_cell_map(run_path);
  fuzz::check_one_line(run.status());
  if (!gt || !run) return 0;
  auto scores = mapping::evaluate_map(*run, gt->maps);
  fuzz::check_one_line(scores.status());
  return 0;
}
