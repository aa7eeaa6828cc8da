// poses.csv two ways: inside a data set folder (Dataset::open, what `run DIR` and `eval` read,
// with a fixed valid calib.yaml beside it) and as the odometry file of a video input
// (read_poses_csv, `run --poses`).
#include "fuzz/fuzz_common.h"
#include "fuzz/seed_files.h"
#include "stereomap/io/dataset.h"
#include "stereomap/pipeline/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  static const auto calib = fuzz::write_scratch("set/calib.yaml", fuzz::kCalibYaml);
  (void)calib;
  const auto poses = fuzz::write_scratch("set/poses.csv", fuzz::as_text(data, size));
  auto set = io::Dataset::open(poses.parent_path());
  fuzz::check_one_line(set.status());
  auto video_poses = pipeline::read_poses_csv(poses);
  fuzz::check_one_line(video_poses.status());
  return 0;
}
