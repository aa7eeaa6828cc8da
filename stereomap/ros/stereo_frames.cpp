#include "stereomap/ros/stereo_frames.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>

#include <opencv2/imgproc.hpp>

#include "stereomap/io/images.h"

namespace stereomap::ros {

double snap_micro(double v) { return std::round(v * 1e6) / 1e6; }

std::string seconds_text(std::uint64_t ns) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%llu.%09llu s", static_cast<unsigned long long>(ns / 1000000000ULL),
                static_cast<unsigned long long>(ns % 1000000000ULL));
  return buf;
}

Expected<cv::Mat> gray_of_image(const ImageMsg& m, int width, int height, const std::string& name) {
  cv::Mat gray;
  if (m.compressed) {
    auto d = io::decode_gray(
        std::string_view(reinterpret_cast<const char*>(m.data.data()), m.data.size()), name);
    if (!d) return d.status();
    gray = *d;
  } else {
    int channels = 0, code = -1;
    if (m.encoding == "mono8" || m.encoding == "8UC1") {
      channels = 1;
    } else if (m.encoding == "bgr8") {
      channels = 3;
      code = cv::COLOR_BGR2GRAY;
    } else if (m.encoding == "rgb8") {
      channels = 3;
      code = cv::COLOR_RGB2GRAY;
    } else {
      return Status::error(name + ": encoding '" + m.encoding +
                           "': stereomap reads mono8, bgr8 and rgb8 (or a CompressedImage)");
    }
    const long long row = static_cast<long long>(m.width) * channels;
    if (m.width <= 0 || m.height <= 0 || m.step < row ||
        static_cast<long long>(m.data.size()) < static_cast<long long>(m.step) * m.height) {
      return Status::error(name + ": " + std::to_string(m.data.size()) + " bytes do not hold " +
                           std::to_string(m.width) + "x" + std::to_string(m.height) + " " +
                           m.encoding + " pixels with step " + std::to_string(m.step));
    }
    const cv::Mat wrapped(m.height, m.width, channels == 1 ? CV_8UC1 : CV_8UC3,
                          const_cast<std::uint8_t*>(m.data.data()), static_cast<std::size_t>(m.step));
    if (code < 0) {
      gray = wrapped.clone();
    } else {
      cv::cvtColor(wrapped, gray, code);
    }
  }
  if (gray.cols != width || gray.rows != height) {
    return Status::error(name + ": is " + std::to_string(gray.cols) + "x" +
                         std::to_string(gray.rows) + ", the camera_info says " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  return gray;
}

bool PoseTrack::add(const PlanarPoseMsg& pose) {
  if (!poses_.empty() && pose.stamp_ns < poses_.back().stamp_ns) return false;
  poses_.push_back(pose);
  return true;
}

std::optional<Pose2D> PoseTrack::at(std::uint64_t ns) const {
  if (poses_.empty() || ns < poses_.front().stamp_ns || ns > poses_.back().stamp_ns) {
    return std::nullopt;
  }
  auto hi = std::lower_bound(poses_.begin(), poses_.end(), ns,
                             [](const PlanarPoseMsg& p, std::uint64_t t) { return p.stamp_ns < t; });
  PlanarPoseMsg p = *hi;
  if (hi->stamp_ns != ns) {
    const PlanarPoseMsg& a = *(hi - 1);
    const double u = static_cast<double>(ns - a.stamp_ns) / static_cast<double>(hi->stamp_ns - a.stamp_ns);
    p.x_m = a.x_m + u * (hi->x_m - a.x_m);
    p.y_m = a.y_m + u * (hi->y_m - a.y_m);
    p.yaw_rad = a.yaw_rad + u * wrap_angle(hi->yaw_rad - a.yaw_rad);
  }
  double deg = snap_micro(rad_to_deg(wrap_angle(p.yaw_rad)));
  if (deg <= -180.0) deg += 360.0;  // (−180, 180], as poses.csv
  return Pose2D{snap_micro(p.x_m * 1000.0), snap_micro(p.y_m * 1000.0), deg_to_rad(deg)};
}

void PoseTrack::forget_before(std::uint64_t ns) {
  while (poses_.size() > 1 && poses_[1].stamp_ns <= ns) poses_.pop_front();
}

std::string PoseTrack::span() const {
  if (poses_.empty()) return "nothing";
  return seconds_text(poses_.front().stamp_ns) + " to " + seconds_text(poses_.back().stamp_ns);
}

}  // namespace stereomap::ros
