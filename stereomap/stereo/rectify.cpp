#include "stereomap/stereo/rectify.h"

#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stereomap::stereo {

namespace {

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

bool share_memory(const cv::Mat& a, const cv::Mat& b) {
  return a.datastart != nullptr && b.datastart != nullptr && a.datastart < b.dataend &&
         b.datastart < a.dataend;
}

}  // namespace

Expected<Rectifier> Rectifier::create(const Calibration& calib) {
  STEREOMAP_RETURN_IF_ERROR(validate(calib).with_context("calibration"));
  Rectifier r;
  r.size_ = cv::Size(calib.image_width, calib.image_height);
  r.rig_ = calib.rig();
  r.passes_through_ = calib.rectified;
  if (r.passes_through_) return r;
  try {
    // P1/P2's left 3x3 block is the rectified camera matrix; the 4th column (the baseline
    // term) does not move pixels and is ignored by the map computation.
    cv::initUndistortRectifyMap(calib.K1, calib.D1, calib.R1, calib.P1, r.size_, CV_16SC2,
                                r.left_map1_, r.left_map2_);
    cv::initUndistortRectifyMap(calib.K2, calib.D2, calib.R2, calib.P2, r.size_, CV_16SC2,
                                r.right_map1_, r.right_map2_);
  } catch (const cv::Exception& e) {
    return Status::error(std::string("calibration: cannot build rectification maps: ") +
                         e.what());
  }
  return r;
}

Status Rectifier::check_input(const cv::Mat& image, Side which) const {
  const char* side = which == Side::kLeft ? "left" : "right";
  if (image.empty()) return Status::error(std::string(side) + " image: empty");
  if (image.size() != size_) {
    return Status::error(std::string(side) + " image is " + size_text(image.size()) +
                         ", the calibration is for " + size_text(size_));
  }
  if ((image.depth() != CV_8U && image.depth() != CV_16U) || image.channels() > 4) {
    return Status::error(std::string(side) + " image: must be 8- or 16-bit with 1 to 4 channels");
  }
  return Status::ok();
}

Status Rectifier::rectify(const cv::Mat& left, const cv::Mat& right, RectifiedPair& out) const {
  STEREOMAP_RETURN_IF_ERROR(check_input(left, Side::kLeft));
  STEREOMAP_RETURN_IF_ERROR(check_input(right, Side::kRight));
  if (passes_through_) {
    out.left = left;
    out.right = right;
    return Status::ok();
  }
  // remap must not write into the memory it reads. `out` may share an input's pixels (after a
  // pass-through, or when the caller rectifies a pair in place), so hold the inputs by header
  // (which keeps their pixels alive) and give an aliased output a fresh buffer.
  const cv::Mat src_left = left, src_right = right;
  for (cv::Mat* dst : {&out.left, &out.right}) {
    if (share_memory(*dst, src_left) || share_memory(*dst, src_right)) dst->release();
  }
  cv::remap(src_left, out.left, left_map1_, left_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  cv::remap(src_right, out.right, right_map1_, right_map2_, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return Status::ok();
}

}  // namespace stereomap::stereo
