// PNG/PGM (and whatever else OpenCV decodes) through our readers: read_gray (frames),
// read_unchanged (maps, thumbnails) and read_disparity (gt/disparity, eval-disparity).
#include "fuzz/fuzz_common.h"
#include "stereomap/io/images.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  const auto path = fuzz::write_scratch("image.png", fuzz::as_text(data, size));
  auto gray = io::read_gray(path);
  fuzz::check_one_line(gray.status());
  if (!gray) return 0;  // the others decode the same bytes: they fail the same way
  fuzz::check_one_line(io::read_unchanged(path).status());
  fuzz::check_one_line(io::read_disparity(path).status());
  return 0;
}
