#include "stereomap/io/video_source.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/images.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

class PairSource final : public FrameSource {
 public:
  PairSource(cv::Mat left, cv::Mat right, std::string name)
      : left_(std::move(left)), right_(std::move(right)), name_(std::move(name)) {}
  Expected<std::optional<StereoFrame>> next() override {
    if (done_) return std::optional<StereoFrame>{};
    done_ = true;
    StereoFrame f;
    f.left = left_;
    f.right = right_;
    f.odometry = Pose2D{};
    f.name = name_;
    return std::optional<StereoFrame>(std::move(f));
  }
  [[nodiscard]] long size() const override { return 1; }

 private:
  cv::Mat left_, right_;
  std::string name_;
  bool done_ = false;
};

class VideoSource final : public FrameSource {
 public:
  VideoSource(cv::VideoCapture cap, std::string input, std::vector<Pose2D> poses, long max_frames)
      : cap_(std::move(cap)), input_(std::move(input)), poses_(std::move(poses)),
        max_frames_(max_frames) {
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    const double count = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    frames_ = count > 0 ? static_cast<long>(count) : -1;
    if (max_frames_ >= 0 && (frames_ < 0 || frames_ > max_frames_)) frames_ = max_frames_;
    if (!poses_.empty() && (frames_ < 0 || frames_ > static_cast<long>(poses_.size()))) {
      frames_ = static_cast<long>(poses_.size());
    }
  }
  Expected<std::optional<StereoFrame>> next() override {
    if (frames_ >= 0 && index_ >= frames_) return std::optional<StereoFrame>{};
    cv::Mat frame;
    if (!cap_.read(frame) || frame.empty()) return std::optional<StereoFrame>{};
    const long i = index_++;
    if (frame.cols % 2 != 0) {
      return Status::error(input_ + ": frame " + std::to_string(i) + " is " +
                           std::to_string(frame.cols) +
                           " pixels wide; side-by-side stereo needs an even width");
    }
    cv::Mat gray;
    if (frame.channels() == 3) {
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    } else if (frame.channels() == 4) {
      cv::cvtColor(frame, gray, cv::COLOR_BGRA2GRAY);
    } else {
      gray = frame;
    }
    const int half = gray.cols / 2;
    StereoFrame f;
    f.index = i;
    f.time_s = fps_ > 0 ? static_cast<double>(i) / fps_ : 0.0;
    f.left = gray(cv::Rect(0, 0, half, gray.rows)).clone();
    f.right = gray(cv::Rect(half, 0, half, gray.rows)).clone();
    f.odometry = poses_.empty() ? Pose2D{} : poses_[static_cast<std::size_t>(i)];
    f.name = input_ + "#" + std::to_string(i);
    return std::optional<StereoFrame>(std::move(f));
  }
  [[nodiscard]] long size() const override { return frames_; }
  [[nodiscard]] double rate_hz() const override { return fps_ > 0 ? fps_ : 0.0; }

 private:
  cv::VideoCapture cap_;
  std::string input_;
  std::vector<Pose2D> poses_;
  long max_frames_;
  long frames_ = -1;
  long index_ = 0;
  double fps_ = 0.0;
};

}  // namespace

Expected<std::unique_ptr<FrameSource>> make_pair_source(const fs::path& left,
                                                        const fs::path& right) {
  auto l = read_gray(left);
  if (!l) return l.status();
  auto r = read_gray(right);
  if (!r) return r.status();
  if (l->size() != r->size()) {
    return Status::error(right.string() + ": size " + std::to_string(r->cols) + "x" +
                         std::to_string(r->rows) + " differs from " + left.string() + "'s " +
                         std::to_string(l->cols) + "x" + std::to_string(l->rows));
  }
  return std::unique_ptr<FrameSource>(
      std::make_unique<PairSource>(*l, *r, left.filename().string()));
}

Expected<std::unique_ptr<FrameSource>> make_video_source(const std::string& input,
                                                         std::vector<Pose2D> poses,
                                                         long max_frames) {
  cv::VideoCapture cap;
  const std::string camera_prefix = "camera:";
  if (input.rfind(camera_prefix, 0) == 0) {
    int device = -1;
    try {
      device = std::stoi(input.substr(camera_prefix.size()));
    } catch (const std::exception&) {
      return Status::error(input + ": camera device must be camera:N with N a number");
    }
    cap.open(device, cv::CAP_V4L2);  // the Linux camera API, no plug-in probing
  } else {
    STEREOMAP_RETURN_IF_ERROR(check_regular_file(input));  // a FIFO would block the open
    // FFmpeg directly: probing every backend (GStreamer, image sequences) is slow, noisy on
    // stderr, and leaks inside third-party plug-ins.
    cap.open(input, cv::CAP_FFMPEG);
  }
  if (!cap.isOpened()) return Status::error(input + ": cannot open as video");
  return std::unique_ptr<FrameSource>(
      std::make_unique<VideoSource>(std::move(cap), input, std::move(poses), max_frames));
}

}  // namespace stereomap::io
