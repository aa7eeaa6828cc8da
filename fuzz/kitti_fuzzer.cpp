// A KITTI odometry sequence (read_kitti, what `run DIR` reads for a KITTI folder): calib.txt,
// poses.txt and times.txt from one input, split by fuzz/input_parts.h
// (`\` then any other byte ends a part; `\\` is a backslash), beside one (empty) image pair.
#include "fuzz/input_parts.h"

#include "fuzz/fuzz_common.h"
#include "stereomap/io/kitti.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  static const auto left = fuzz::write_scratch("seq/image_0/000000.png", "");
  static const auto right = fuzz::write_scratch("seq/image_1/000000.png", "");
  (void)left;
  (void)right;
  fuzz::InputParts in(data, size);
  const std::string calib = in.next();
  const std::string poses = in.next();
  const std::string times = in.rest();
  const auto dir = fuzz::write_scratch("seq/calib.txt", calib).parent_path();
  fuzz::write_scratch("seq/poses.txt", poses);
  fuzz::write_scratch("seq/times.txt", times);
  auto seq = io::read_kitti(dir);
  fuzz::check_one_line(seq.status());
  return 0;
}
