#pragma once
// Test support: a FrameSource that yields a list written by the test, frames and errors in order,
// then the end, for the tests of the sources that wrap another one.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "stereomap/io/frame_source.h"

namespace stereomap::io::testing {

class ScriptedSource final : public FrameSource {
 public:
  explicit ScriptedSource(std::vector<Expected<StereoFrame>> script, long size = -1,
                          double rate_hz = 0.0)
      : script_(std::move(script)), size_(size), rate_hz_(rate_hz) {}
  Expected<std::optional<StereoFrame>> next() override {
    if (next_ >= script_.size()) return std::optional<StereoFrame>{};
    Expected<StereoFrame>& item = script_[next_++];
    if (!item) return item.status();
    return std::optional<StereoFrame>(std::move(*item));
  }
  [[nodiscard]] long size() const override { return size_; }
  [[nodiscard]] double rate_hz() const override { return rate_hz_; }

 private:
  std::vector<Expected<StereoFrame>> script_;
  std::size_t next_ = 0;
  long size_;
  double rate_hz_;
};

/// A frame of flat gray images (left `gray`, right `gray` / 2) named "frame-<index>".
inline StereoFrame flat_frame(long index, int width, int height, int gray) {
  StereoFrame f;
  f.index = index;
  f.time_s = 0.1 * static_cast<double>(index);
  f.left = cv::Mat(height, width, CV_8UC1, cv::Scalar(gray));
  f.right = cv::Mat(height, width, CV_8UC1, cv::Scalar(gray / 2));
  f.odometry = Pose2D{10.0 * static_cast<double>(index), 0.0, 0.0};
  f.name = "frame-" + std::to_string(index);
  return f;
}

}  // namespace stereomap::io::testing
