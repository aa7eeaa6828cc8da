// sonar.csv inside a data set folder (Dataset::open), beside a fixed valid calib.yaml and a
// two-frame poses.csv.
#include "fuzz/fuzz_common.h"
#include "fuzz/seed_files.h"
#include "stereomap/io/dataset.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  static const auto calib = fuzz::write_scratch("set/calib.yaml", fuzz::kCalibYaml);
  static const auto poses = fuzz::write_scratch("set/poses.csv", fuzz::kPosesCsv);
  (void)calib;
  const auto sonar = fuzz::write_scratch("set/sonar.csv", fuzz::as_text(data, size));
  auto set = io::Dataset::open(sonar.parent_path());
  fuzz::check_one_line(set.status());
  return 0;
}
