#pragma once
// The stereomap data set folder (docs/dataset-format.md): what `simulate` writes and `run`
// reads. calib.yaml, left/ and right/ images, poses.csv (odometry and, when known, the true
// pose), optional sonar.csv, optional gt/ (disparity, depth, maps). The writer appends and
// flushes the CSV files frame by frame after the frame's images are on disk, so a killed run
// leaves a valid data set of the frames it finished.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::io {

/// A sonar transducer on the robot (robot frame: x forward, y left; yaw 0 = forward).
struct SonarTransducer {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double yaw_deg = 0.0;
};

/// The sonar ring a sonar.csv was recorded with (its header).
struct SonarSetup {
  std::vector<SonarTransducer> transducers;
  double cone_deg = 30.0;
  double min_range_mm = 150.0;
  double max_range_mm = 5000.0;
};

/// Limits on sonar.csv's setup (docs/formats.md#limits): each transducer within 10 m of the
/// robot's centre, at most 64 of them, ranges up to 50 m (the thesis's Pioneer: 16, 5 m).
inline constexpr double kMaxSonarOffsetMm = 10000.0;
inline constexpr std::size_t kMaxSonarTransducers = 64;
inline constexpr double kMaxSonarRangeMm = 50000.0;

/// Range value meaning "no echo" in sonar.csv and in SonarFrame::ranges_mm.
inline constexpr double kNoEcho = -1.0;

/// One line of poses.csv.
struct DatasetFrame {
  int index = 0;        ///< frame number; images are left/<index as %06d>.png
  double time_s = 0.0;
  Pose2D odometry;      ///< what the robot's odometry reported
  std::optional<Pose2D> truth;  ///< the true pose (simulated data sets)
};

/// One line of sonar.csv.
struct SonarFrame {
  int index = 0;
  double time_s = 0.0;
  std::vector<double> ranges_mm;  ///< per transducer, kNoEcho when none
};

/// Whether an existing data set in the output folder may be overwritten.
enum class OverwriteMode { kRefuse, kOverwrite };

/// Writes a data set frame by frame.
class DatasetWriter {
 public:
  /// Creates the folder layout and writes calib.yaml and the CSV headers. Fails when `dir`
  /// already holds a poses.csv and `mode` is kRefuse.
  static Expected<DatasetWriter> create(const std::filesystem::path& dir,
                                        const stereo::Calibration& calib,
                                        const std::optional<SonarSetup>& sonar,
                                        OverwriteMode mode);

  /// Writes frame `f`'s images (8-bit gray, the calibration's size), optional ground truth
  /// (disparity CV_32F in px, depth CV_32F in mm; empty Mats are skipped), then appends and
  /// flushes its poses.csv line and, when the set has sonar, its sonar.csv line.
  Status write_frame(const DatasetFrame& f, const cv::Mat& left, const cv::Mat& right,
                     const cv::Mat& gt_disparity, const cv::Mat& gt_depth_mm,
                     const std::vector<double>* sonar_ranges_mm);

  /// Writes a whole-file extra (scene.json and the like) atomically, relative to the folder.
  Status write_extra(const std::filesystem::path& relative, const std::string& bytes);

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] int frames_written() const { return frames_; }

 private:
  DatasetWriter() = default;
  std::filesystem::path dir_;
  stereo::Calibration calib_;
  std::optional<SonarSetup> sonar_;
  std::unique_ptr<std::ofstream> poses_, sonar_csv_;
  int frames_ = 0;
};

/// How a reader treats a last CSV line cut short (a run killed while writing it).
enum class TruncatedTail { kDropAndNote, kError };

struct DatasetReadOptions {
  TruncatedTail truncated_tail = TruncatedTail::kDropAndNote;
};

/// A stereo pair as read from disk.
struct StereoPair {
  cv::Mat left;   ///< CV_8UC1
  cv::Mat right;  ///< CV_8UC1
};

/// Reads a data set folder. Opening reads calib.yaml, poses.csv and sonar.csv and checks them
/// (every error names the file and line); images are read per frame on demand.
class Dataset {
 public:
  static Expected<Dataset> open(const std::filesystem::path& dir,
                                const DatasetReadOptions& options = {});

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] const stereo::Calibration& calibration() const { return calib_; }
  [[nodiscard]] int size() const { return static_cast<int>(frames_.size()); }
  [[nodiscard]] const std::vector<DatasetFrame>& frames() const { return frames_; }
  /// Whether poses.csv carries the true pose.
  [[nodiscard]] bool has_truth() const { return has_truth_; }

  /// Left and right images of the i-th frame (0 <= i < size()); errors name the file.
  [[nodiscard]] Expected<StereoPair> read_pair(int i) const;
  /// Ground-truth disparity (CV_32F, px, 0 = unknown) of the i-th frame, if the set has it.
  [[nodiscard]] Expected<cv::Mat> read_gt_disparity(int i) const;
  [[nodiscard]] bool has_gt_disparity() const;

  /// Sonar readings, one per frame line of sonar.csv, when the set has sonar.
  [[nodiscard]] const std::optional<SonarSetup>& sonar_setup() const { return sonar_setup_; }
  [[nodiscard]] const std::vector<SonarFrame>& sonar() const { return sonar_; }

  /// gt/map.yaml and gt/visible.yaml when present.
  [[nodiscard]] std::optional<std::filesystem::path> gt_map_yaml() const;
  [[nodiscard]] std::optional<std::filesystem::path> gt_visible_yaml() const;

  /// Things the reader accepted but a user should know (a dropped truncated last line).
  [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

  /// The image path of frame number `index` in `side` ("left", "right", "gt/disparity").
  [[nodiscard]] std::filesystem::path image_path(const std::string& side, int index) const;

 private:
  Dataset() = default;
  std::filesystem::path dir_;
  stereo::Calibration calib_;
  std::vector<DatasetFrame> frames_;
  bool has_truth_ = false;
  std::optional<SonarSetup> sonar_setup_;
  std::vector<SonarFrame> sonar_;
  std::vector<std::string> notes_;
};

/// "000042" for 42: the frame file stem.
std::string frame_stem(int index);

}  // namespace stereomap::io
