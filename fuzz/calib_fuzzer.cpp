// calib.yaml and every calibration format read_calibration() takes by content (stereomap's own,
// OpenCV FileStorage YAML/XML, a ROS camera_info pair): the function `run --calib`, `disparity
// --calib` and `rectify` call. The input is the left file; a fixed valid right.yaml sits beside
// it for the camera_info pair.
#include "fuzz/fuzz_common.h"
#include "stereomap/io/calib.h"
#include "stereomap/stereo/camera_calibration.h"

namespace {
constexpr const char* kRightCameraInfo = R"(image_width: 64
image_height: 48
camera_name: right
camera_matrix: {rows: 3, cols: 3, data: [50, 0, 32, 0, 50, 24, 0, 0, 1]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}
rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}
projection_matrix: {rows: 3, cols: 4, data: [50, 0, 32, -5, 0, 50, 24, 0, 0, 0, 1, 0]}
)";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  static const auto right = fuzz::write_scratch("right.yaml", kRightCameraInfo);
  (void)right;
  const auto left = fuzz::write_scratch("left.yaml", fuzz::as_text(data, size));
  auto calib = io::read_calibration(left);
  fuzz::check_one_line(calib.status());
  if (calib && !stereo::validate(*calib).is_ok()) {
    fuzz::broken("read_calibration accepted an invalid calibration");
  }
  return 0;
}
