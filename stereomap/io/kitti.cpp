#include "stereomap/io/kitti.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "stereomap/core/files.h"
#include "stereomap/io/images.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

Status line_error(const fs::path& file, int line, const std::string& what) {
  return Status::error(file.string() + ":" + std::to_string(line) + ": " + what);
}

// Reads whitespace-separated finite numbers; false when a token is not a finite number.
bool parse_numbers(std::istringstream& in, std::vector<double>& out) {
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return true;
}

Expected<std::vector<fs::path>> list_images(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".pgm")) {
      files.push_back(e.path());
    }
  }
  if (ec) return Status::error(dir.string() + ": cannot list: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

class KittiSource final : public FrameSource {
 public:
  KittiSource(KittiSequence seq, const Mount& mount)
      : seq_(std::move(seq)), mount_inverse_(mount.planar().inverse()) {}

  Expected<std::optional<StereoFrame>> next() override {
    if (next_ >= seq_.left.size()) return std::optional<StereoFrame>{};
    const std::size_t i = next_++;
    StereoFrame f;
    f.index = static_cast<long>(i);
    f.name = seq_.left[i].filename().string();
    f.time_s = i < seq_.times_s.size() ? seq_.times_s[i] : static_cast<double>(i) / 10.0;
    if (i < seq_.camera_poses.size()) f.odometry = seq_.camera_poses[i].compose(mount_inverse_);
    auto l = read_gray(seq_.left[i]);
    if (!l) return l.status();
    auto r = read_gray(seq_.right[i]);
    if (!r) return r.status();
    if (l->size() != r->size()) {
      return Status::error(seq_.right[i].string() + ": size " + std::to_string(r->cols) + "x" +
                           std::to_string(r->rows) + " differs from the left image's " +
                           std::to_string(l->cols) + "x" + std::to_string(l->rows));
    }
    f.left = *l;
    f.right = *r;
    return std::optional<StereoFrame>(std::move(f));
  }
  [[nodiscard]] long size() const override { return static_cast<long>(seq_.left.size()); }
  [[nodiscard]] double rate_hz() const override {
    if (seq_.times_s.size() < 2) return 10.0;  // KITTI's cameras run at 10 Hz
    const double span = seq_.times_s.back() - seq_.times_s.front();
    return span > 0 ? static_cast<double>(seq_.times_s.size() - 1) / span : 10.0;
  }

 private:
  KittiSequence seq_;
  Pose2D mount_inverse_;
  std::size_t next_ = 0;
};

}  // namespace

Pose2D kitti_pose_to_planar(const double m[12]) {
  // Row-major [R|t]: the camera's forward axis in the world is R's third column.
  const double fwd_x = m[2], fwd_z = m[10];
  return {m[11] * 1000.0, -m[3] * 1000.0, std::atan2(-fwd_x, fwd_z)};
}

bool is_kitti_dir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "calib.txt", ec) &&
         ((fs::is_directory(dir / "image_0", ec) && fs::is_directory(dir / "image_1", ec)) ||
          (fs::is_directory(dir / "image_l", ec) && fs::is_directory(dir / "image_r", ec)));
}

Expected<KittiSequence> read_kitti(const fs::path& dir) {
  KittiSequence seq;
  std::error_code ec;
  fs::path ldir = dir / "image_0", rdir = dir / "image_1";
  if (!fs::is_directory(ldir, ec)) {
    ldir = dir / "image_l";
    rdir = dir / "image_r";
  }
  if (!fs::is_directory(ldir, ec) || !fs::is_directory(rdir, ec)) {
    return Status::error(dir.string() + ": no image_0/ + image_1/ (or image_l/ + image_r/)");
  }
  auto left = list_images(ldir);
  if (!left) return left.status();
  auto right = list_images(rdir);
  if (!right) return right.status();
  if (left->empty()) return Status::error(ldir.string() + ": no images");
  if (left->size() != right->size()) {
    return Status::error(rdir.string() + ": " + std::to_string(right->size()) +
                         " images, but " + ldir.string() + " has " +
                         std::to_string(left->size()));
  }
  seq.left = std::move(*left);
  seq.right = std::move(*right);

  // calib.txt: "P0: 12 numbers" and "P1: 12 numbers" (other named lines ignored). Excerpts
  // often drop the names: without any "P0:" line, the first two lines of exactly 12 numbers are
  // P0 and P1 (the benchmark's order P0, P1, P2, P3).
  const fs::path calib = dir / "calib.txt";
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(calib));
  auto calib_text = read_file(calib, kMaxSettingsFileBytes, "a calibration");
  if (!calib_text) return calib_text.status();
  std::istringstream in(*calib_text);
  std::vector<double> p0, p1;
  std::vector<std::vector<double>> bare;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key)) continue;
    if (key != "P0:" && key != "P1:") {
      std::istringstream whole(line);
      std::vector<double> v;
      if (parse_numbers(whole, v) && v.size() == 12) bare.push_back(std::move(v));
      continue;
    }
    std::vector<double> v;
    if (!parse_numbers(ls, v) || v.size() != 12) {
      return line_error(calib, n, key + " needs 12 finite numbers");
    }
    (key == "P0:" ? p0 : p1) = v;
  }
  if (p0.empty() && p1.empty() && bare.size() >= 2) {
    p0 = bare[0];
    p1 = bare[1];
  }
  if (p0.empty() || p1.empty()) {
    return Status::error(calib.string() +
                         ": needs P0: and P1: (or, without names, two rows of 12 numbers: P0 "
                         "then P1)");
  }
  if (!(p0[0] > 0) || !(p1[0] > 0)) {
    return Status::error(calib.string() + ": focal length (P0/P1 first value) must be > 0");
  }
  const double baseline_m = -p1[3] / p1[0];
  if (!(baseline_m > 0)) {
    return Status::error(calib.string() + ": P1 gives baseline " + std::to_string(baseline_m) +
                         " m; must be > 0 (P1[3] = -fx·B)");
  }
  seq.rig.intrinsics = {p0[0], p0[5], p0[2], p0[6], 0, 0};
  seq.rig.baseline_mm = baseline_m * 1000.0;

  const fs::path poses = dir / "poses.txt";
  if (fs::exists(poses, ec)) {
    STEREOMAP_RETURN_IF_ERROR(check_regular_file(poses));
    std::ifstream pin(poses);
    if (!pin) return Status::error(poses.string() + ": cannot open");
    for (int n = 1; std::getline(pin, line); ++n) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream ls(line);
      std::vector<double> v;
      if (!parse_numbers(ls, v) || v.size() != 12) {
        return line_error(poses, n, "needs 12 finite numbers (a 3x4 pose)");
      }
      seq.camera_poses.push_back(kitti_pose_to_planar(v.data()));
    }
    if (seq.camera_poses.size() < seq.left.size()) {
      return Status::error(poses.string() + ": " + std::to_string(seq.camera_poses.size()) +
                           " poses for " + std::to_string(seq.left.size()) +
                           " frames (truncated?)");
    }
  }
  const fs::path times = dir / "times.txt";
  if (fs::exists(times, ec)) {
    STEREOMAP_RETURN_IF_ERROR(check_regular_file(times));
    std::ifstream tin(times);
    for (int n = 1; std::getline(tin, line); ++n) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      std::istringstream ls(line);
      std::vector<double> v;
      if (!parse_numbers(ls, v) || v.size() != 1) return line_error(times, n, "needs one number");
      seq.times_s.push_back(v[0]);
    }
  }
  return seq;
}

std::unique_ptr<FrameSource> make_kitti_source(KittiSequence seq, const Mount& mount) {
  return std::make_unique<KittiSource>(std::move(seq), mount);
}

}  // namespace stereomap::io
