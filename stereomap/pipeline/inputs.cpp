#include "stereomap/pipeline/inputs.h"

#include <algorithm>
#include <cmath>

#include "stereomap/core/files.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/csv.h"
#include "stereomap/io/dataset.h"
#include "stereomap/io/dataset_source.h"
#include "stereomap/io/images.h"
#include "stereomap/io/kitti.h"
#include "stereomap/io/rectifying_source.h"
#include "stereomap/io/video_source.h"
#include "stereomap/stereo/rectify.h"

namespace stereomap::pipeline {

namespace fs = std::filesystem;

namespace {

// KITTI's cameras sit 1.65 m above the road (its setup description); used when the config
// does not say.
constexpr double kKittiCameraHeightMm = 1650.0;

bool is_dataset_dir(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "calib.yaml", ec) && fs::is_regular_file(dir / "poses.csv", ec);
}

// The camera for inputs that carry no calibration of their own: --calib or the config.
Expected<std::pair<StereoRig, std::optional<stereo::Rectifier>>> camera_for(
    const InputSpec& spec, const PipelineConfig& config, int width, int height,
    std::optional<Mount>& mount_out) {
  if (config.camera.use) {
    StereoRig rig{{config.camera.fx, config.camera.fy, config.camera.cx, config.camera.cy,
                   width, height},
                  config.camera.baseline_mm};
    return std::pair{rig, std::optional<stereo::Rectifier>{}};
  }
  if (!spec.calib) {
    return Status::error("this input has no calibration: give --calib calib.yaml or a camera: "
                         "section in the config");
  }
  auto calib = io::read_calibration(*spec.calib);
  if (!calib) return calib.status();
  if (calib->image_width != width || calib->image_height != height) {
    return Status::error(spec.calib->string() + ": is for " + std::to_string(calib->image_width) +
                         "x" + std::to_string(calib->image_height) + " images, the input's are " +
                         std::to_string(width) + "x" + std::to_string(height));
  }
  mount_out = calib->mount;
  if (calib->rectified) return std::pair{calib->rig(), std::optional<stereo::Rectifier>{}};
  auto rect = stereo::Rectifier::create(*calib);
  if (!rect) return rect.status().with_context(spec.calib->string());
  StereoRig rig = rect->rig();
  return std::pair{rig, std::optional<stereo::Rectifier>(std::move(*rect))};
}

std::vector<mapping::SonarSensor> ring_of(const io::SonarSetup& setup) {
  std::vector<mapping::SonarSensor> ring;
  for (const auto& t : setup.transducers) ring.push_back({t.x_mm, t.y_mm, deg_to_rad(t.yaw_deg)});
  return ring;
}

}  // namespace

Expected<std::vector<Pose2D>> read_poses_csv(const fs::path& path) {
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  auto csv = io::CsvFile::read(path, {io::CsvHeader::kOptional});
  if (!csv) return csv.status();
  // A header naming the five columns places them; without one (or with other names, as files
  // before the one CSV reader had) they are the first five, in this order. Later ones are not read.
  constexpr const char* kColumns = "frame,time_s,x_mm,y_mm,theta_deg";
  const char* const names[5] = {"frame", "time_s", "x_mm", "y_mm", "theta_deg"};
  std::vector<std::size_t> at = {0, 1, 2, 3, 4};
  if (csv->header() && csv->column(names[0]) && csv->column(names[1]) && csv->column(names[2]) &&
      csv->column(names[3]) && csv->column(names[4])) {
    STEREOMAP_RETURN_IF_ERROR(csv->require_columns(names, kColumns));
    at = csv->positions(names);
  }
  const std::size_t needed = *std::max_element(at.begin(), at.end()) + 1;
  std::vector<Pose2D> poses;
  for (const io::CsvRecord& r : csv->records()) {
    if (r.fields.size() < needed) {
      return csv->error(r.line, "has " + std::to_string(r.fields.size()) + " fields, needs " +
                                    kColumns);
    }
    double v[5];
    STEREOMAP_RETURN_IF_ERROR(csv->numbers(r, at, names, v));
    poses.push_back({v[2], v[3], deg_to_rad(v[4])});
  }
  return poses;
}

Expected<OpenedInput> open_input(const InputSpec& spec, const PipelineConfig& config) {
  OpenedInput in;
  std::error_code ec;
  if (spec.paths.empty() || spec.paths.size() > 2) {
    return Status::error("INPUT: give a data set folder, a KITTI folder, a video, camera:N, "
                         "or LEFT RIGHT image files");
  }
  // Only a simulated data set has true disparity; every other input is refused up front.
  if (config.matcher.kind == stereo::MatcherKind::kGroundTruth) {
    const bool folder = spec.paths.size() == 1 && fs::is_directory(spec.paths[0], ec);
    if (!(folder && is_dataset_dir(spec.paths[0]))) {
      const std::string what = folder
                                   ? (fs::path(spec.paths[0]) / "gt" / "disparity").string() +
                                         ": no such folder; "
                                   : spec.paths[0] + ": not a data set; ";
      return Status::error(what +
                           "--matcher ground-truth needs a simulated data set with gt/disparity");
    }
  }
  if (spec.paths.size() == 2) {
    auto src = io::make_pair_source(spec.paths[0], spec.paths[1]);
    if (!src) return src.status();
    auto left = io::read_gray(spec.paths[0]);  // for the size; the source checked it reads
    if (!left) return left.status();
    const int w = left->cols, h = left->rows;
    std::optional<Mount> mount;
    auto cam = camera_for(spec, config, w, h, mount);
    if (!cam) return cam.status();
    in.rig = cam->first;
    in.source = std::move(*src);
    if (cam->second) {
      in.source = io::make_rectifying_source(std::move(in.source), std::move(*cam->second));
    }
    in.mount = effective_mount(config, mount.value_or(Mount{}));
    in.kind = "pair";
    in.name = spec.paths[0] + " " + spec.paths[1];
    return in;
  }
  const fs::path p = spec.paths[0];
  if (fs::is_directory(p, ec)) {
    if (is_dataset_dir(p)) {
      auto ds = io::Dataset::open(p);
      if (!ds) return ds.status();
      in.rig = ds->calibration().rig();
      in.mount = effective_mount(config, ds->calibration().mount.value_or(Mount{}));
      if (ds->sonar_setup()) in.sonar_ring = ring_of(*ds->sonar_setup());
      in.notes = ds->notes();
      if (ds->gt_map_yaml()) in.ground_truth = p / "gt";
      const bool raw = !ds->calibration().rectified;
      std::optional<stereo::Rectifier> rect;
      if (raw) {
        auto r = stereo::Rectifier::create(ds->calibration());
        if (!r) return r.status().with_context((p / "calib.yaml").string());
        in.rig = r->rig();
        rect.emplace(std::move(*r));
      }
      const bool gt = config.matcher.kind == stereo::MatcherKind::kGroundTruth;
      if (gt && !ds->has_gt_disparity()) {
        return Status::error((p / "gt" / "disparity").string() +
                             ": no such folder; --matcher ground-truth needs a simulated data set "
                             "with true disparity");
      }
      if (gt && raw) {
        return Status::error((p / "calib.yaml").string() +
                             ": --matcher ground-truth needs rectified images (gt/disparity is of "
                             "the rectified pair)");
      }
      in.source = io::make_dataset_source(std::move(*ds),
                                          gt ? io::GtDisparity::kRead : io::GtDisparity::kSkip);
      if (rect) in.source = io::make_rectifying_source(std::move(in.source), std::move(*rect));
      in.kind = "dataset";
      in.name = p.string();
      return in;
    }
    if (io::is_kitti_dir(p)) {
      auto seq = io::read_kitti(p);
      if (!seq) return seq.status();
      // The image size comes from the first left image.
      auto first = io::make_pair_source(seq->left.front(), seq->right.front());
      if (!first) return first.status();
      auto f = (*first)->next();
      in.rig = seq->rig;
      in.rig.intrinsics.width = (*f)->left.cols;
      in.rig.intrinsics.height = (*f)->left.rows;
      Mount base;
      base.height_mm = kKittiCameraHeightMm;
      in.mount = effective_mount(config, base);
      in.source = io::make_kitti_source(std::move(*seq), in.mount);
      in.kind = "kitti";
      in.name = p.string();
      return in;
    }
    return Status::error(p.string() + ": neither a stereomap data set (calib.yaml, poses.csv, "
                         "left/, right/) nor a KITTI sequence (calib.txt, image_0/, image_1/)");
  }
  // A video file or a camera device.
  std::vector<Pose2D> poses;
  if (spec.poses_csv) {
    auto ps = read_poses_csv(*spec.poses_csv);
    if (!ps) return ps.status();
    poses = std::move(*ps);
  }
  if (p.string().rfind("camera:", 0) != 0 && !fs::exists(p, ec)) {
    return Status::error(p.string() + ": no such file or folder");
  }
  auto src = io::make_video_source(p.string(), poses);
  if (!src) return src.status();
  // The first frame gives the size; the stream then starts with it.
  auto f = (*src)->next();
  if (!f) return f.status();
  if (!f->has_value()) return Status::error(p.string() + ": no frames");
  const int w = (*f)->left.cols, h = (*f)->left.rows;
  std::optional<Mount> mount;
  auto cam = camera_for(spec, config, w, h, mount);
  if (!cam) return cam.status();
  in.rig = cam->first;
  in.source = io::prepend_frame(std::move(**f), std::move(*src));
  if (cam->second) {
    in.source = io::make_rectifying_source(std::move(in.source), std::move(*cam->second));
  }
  in.mount = effective_mount(config, mount.value_or(Mount{}));
  in.kind = "video";
  in.name = p.string();
  return in;
}

}  // namespace stereomap::pipeline
