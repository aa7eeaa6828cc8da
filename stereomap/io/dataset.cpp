#include "stereomap/io/dataset.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>

#include "stereomap/core/files.h"
#include "stereomap/core/number_text.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/csv.h"
#include "stereomap/io/images.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPosesHeader =
    "frame,time_s,x_mm,y_mm,theta_deg,true_x_mm,true_y_mm,true_theta_deg";

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string frame_stem(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf;
}

Expected<DatasetWriter> DatasetWriter::create(const fs::path& dir, const stereo::Calibration& calib,
                                              const std::optional<SonarSetup>& sonar,
                                              OverwriteMode mode) {
  std::error_code ec;
  if (fs::exists(dir / "poses.csv", ec) && mode == OverwriteMode::kRefuse) {
    return Status::error(dir.string() + ": already holds a data set (poses.csv); choose another "
                         "folder or allow overwriting");
  }
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    return Status::error(dir.string() + ": exists and is not a folder");
  }
  for (const char* sub : {"left", "right", "gt/disparity", "gt/depth"}) {
    fs::create_directories(dir / sub, ec);
    if (ec) return Status::error((dir / sub).string() + ": cannot create: " + ec.message());
  }
  stereo::Calibration c = calib;
  c.rectified = true;
  STEREOMAP_RETURN_IF_ERROR(write_calibration(dir / "calib.yaml", c));
  DatasetWriter w;
  w.dir_ = dir;
  w.calib_ = c;
  w.sonar_ = sonar;
  w.poses_ = std::make_unique<std::ofstream>(dir / "poses.csv", std::ios::trunc);
  if (!*w.poses_) {
    return Status::error((dir / "poses.csv").string() + ": cannot open for writing: " +
                         std::strerror(errno));
  }
  *w.poses_ << kPosesHeader << "\n" << std::flush;
  if (sonar) {
    w.sonar_csv_ = std::make_unique<std::ofstream>(dir / "sonar.csv", std::ios::trunc);
    if (!*w.sonar_csv_) {
      return Status::error((dir / "sonar.csv").string() + ": cannot open for writing");
    }
    auto& o = *w.sonar_csv_;
    o << "# stereomap-sonar 1 cone_deg=" << sonar->cone_deg
      << " min_range_mm=" << sonar->min_range_mm << " max_range_mm=" << sonar->max_range_mm
      << " no_echo=-1\n";
    for (std::size_t i = 0; i < sonar->transducers.size(); ++i) {
      const SonarTransducer& t = sonar->transducers[i];
      o << "# transducer " << i << " x_mm=" << t.x_mm << " y_mm=" << t.y_mm
        << " yaw_deg=" << t.yaw_deg << "\n";
    }
    o << "frame,time_s";
    for (std::size_t i = 0; i < sonar->transducers.size(); ++i) o << ",s" << i << "_mm";
    o << "\n" << std::flush;
  } else {
    fs::remove(dir / "sonar.csv", ec);
  }
  return w;
}

Status DatasetWriter::write_frame(const DatasetFrame& f, const cv::Mat& left,
                                  const cv::Mat& right, const cv::Mat& gt_disparity,
                                  const cv::Mat& gt_depth_mm,
                                  const std::vector<double>* sonar_ranges_mm) {
  for (const cv::Mat* m : {&left, &right}) {
    if (m->type() != CV_8UC1 || m->cols != calib_.image_width || m->rows != calib_.image_height) {
      return Status::error("frame " + std::to_string(f.index) + ": images must be 8-bit gray " +
                           std::to_string(calib_.image_width) + "x" +
                           std::to_string(calib_.image_height));
    }
  }
  const std::string stem = frame_stem(f.index) + ".png";
  STEREOMAP_RETURN_IF_ERROR(write_image(dir_ / "left" / stem, left));
  STEREOMAP_RETURN_IF_ERROR(write_image(dir_ / "right" / stem, right));
  if (!gt_disparity.empty()) {
    STEREOMAP_RETURN_IF_ERROR(write_disparity_png(dir_ / "gt" / "disparity" / stem, gt_disparity));
  }
  if (!gt_depth_mm.empty()) {
    // Depth as 16-bit millimetres (0 = nothing hit, saturates at 65.535 m).
    cv::Mat d16;
    gt_depth_mm.convertTo(d16, CV_16U, 1.0, 0.0);
    STEREOMAP_RETURN_IF_ERROR(write_image(dir_ / "gt" / "depth" / stem, d16));
  }
  // The CSV lines go last, so every line on disk has its images.
  std::string line = std::to_string(f.index) + "," + fixed(f.time_s, 4) + "," +
                     fixed(f.odometry.x_mm, 3) + "," + fixed(f.odometry.y_mm, 3) + "," +
                     fixed(rad_to_deg(f.odometry.theta_rad), 4);
  if (f.truth) {
    line += "," + fixed(f.truth->x_mm, 3) + "," + fixed(f.truth->y_mm, 3) + "," +
            fixed(rad_to_deg(f.truth->theta_rad), 4);
  } else {
    line += ",,,";
  }
  *poses_ << line << "\n" << std::flush;
  if (!*poses_) return Status::error((dir_ / "poses.csv").string() + ": write failed");
  if (sonar_csv_) {
    if (sonar_ranges_mm == nullptr || sonar_ranges_mm->size() != sonar_->transducers.size()) {
      return Status::error("frame " + std::to_string(f.index) + ": needs " +
                           std::to_string(sonar_->transducers.size()) + " sonar readings");
    }
    std::string s = std::to_string(f.index) + "," + fixed(f.time_s, 4);
    for (double r : *sonar_ranges_mm) s += "," + (r < 0 ? std::string("-1") : fixed(r, 1));
    *sonar_csv_ << s << "\n" << std::flush;
    if (!*sonar_csv_) return Status::error((dir_ / "sonar.csv").string() + ": write failed");
  }
  ++frames_;
  return Status::ok();
}

Status DatasetWriter::write_extra(const fs::path& relative, const std::string& bytes) {
  std::error_code ec;
  fs::create_directories((dir_ / relative).parent_path(), ec);
  return write_file_atomically(dir_ / relative, bytes);
}

fs::path Dataset::image_path(const std::string& side, int index) const {
  return dir_ / side / (frame_stem(index) + ".png");
}

Expected<Dataset> Dataset::open(const fs::path& dir, const DatasetReadOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::error(dir.string() + ": no such folder");
  Dataset d;
  d.dir_ = dir;
  auto calib = read_calibration(dir / "calib.yaml");
  if (!calib) return calib.status();
  d.calib_ = *calib;

  // poses.csv: columns by header name, so files without the truth columns work too.
  auto csv = CsvFile::read(dir / "poses.csv", {CsvHeader::kRequired});
  if (!csv) return csv.status();
  const std::string& pname = csv->name();
  if (!csv->header()) return Status::error(pname + ": empty (needs a header line)");
  const char* const names[5] = {"frame", "time_s", "x_mm", "y_mm", "theta_deg"};
  STEREOMAP_RETURN_IF_ERROR(csv->require_columns(names, kPosesHeader));
  const std::vector<std::size_t> at = csv->positions(names);
  const char* const truth_names[3] = {"true_x_mm", "true_y_mm", "true_theta_deg"};
  const bool truth_cols = csv->column(truth_names[0]) && csv->column(truth_names[1]) &&
                          csv->column(truth_names[2]);
  const std::vector<std::size_t> truth_at =
      truth_cols ? csv->positions(truth_names) : std::vector<std::size_t>{};
  for (const CsvRecord& r : csv->records()) {
    Status problem = csv->check_fields_match_header(r);
    DatasetFrame fr;
    double v[5] = {0, 0, 0, 0, 0};
    if (problem.is_ok()) problem = csv->numbers(r, at, names, v);
    if (problem.is_ok() && (v[0] != std::floor(v[0]) || v[0] < 0 || v[0] > 99999999)) {
      problem = csv->field_error(r, at[0], "frame", "must be a whole number >= 0");
    }
    if (problem.is_ok()) {
      fr.index = static_cast<int>(v[0]);
      fr.time_s = v[1];
      fr.odometry = {v[2], v[3], deg_to_rad(v[4])};
      if (truth_cols && !(r.fields[truth_at[0]].empty() && r.fields[truth_at[1]].empty() &&
                          r.fields[truth_at[2]].empty())) {
        double t[3] = {0, 0, 0};
        problem = csv->numbers(r, truth_at, truth_names, t);
        if (problem.is_ok()) fr.truth = Pose2D{t[0], t[1], deg_to_rad(t[2])};
      }
      if (problem.is_ok() && !d.frames_.empty()) {
        if (fr.index <= d.frames_.back().index) {
          problem = csv->error(r.line, "frame " + std::to_string(fr.index) +
                                           " does not follow frame " +
                                           std::to_string(d.frames_.back().index));
        } else if (fr.time_s < d.frames_.back().time_s) {
          problem = csv->error(r.line, "time_s goes backwards");
        }
      }
    }
    if (!problem.is_ok()) {
      // A kill while the writer appended leaves a last line without its newline: keep what
      // came before it and say so, unless asked to be strict.
      if (r.unterminated && options.truncated_tail == TruncatedTail::kDropAndNote) {
        d.notes_.push_back(
            csv->error(r.line, "last line is cut short; ignored (" + problem.message() + ")")
                .message());
        break;
      }
      return problem;
    }
    d.has_truth_ = d.frames_.empty() ? fr.truth.has_value() : (d.has_truth_ && fr.truth);
    d.frames_.push_back(fr);
  }
  if (d.frames_.empty()) return Status::error(pname + ": no frames");

  // sonar.csv, optional. Its ring is in the comment lines above the header; comments below it
  // are only comments.
  const fs::path sonar_path = dir / "sonar.csv";
  if (fs::exists(sonar_path, ec)) {
    auto sc = CsvFile::read(sonar_path, {CsvHeader::kRequired});
    if (!sc) return sc.status();
    const std::string& sname = sc->name();
    if (!sc->header()) return Status::error(sname + ": no header line");
    const CsvRecord& header = *sc->header();
    SonarSetup setup;
    for (const CsvComment& comment : sc->comments()) {
      if (comment.line > header.line) break;
      std::istringstream in(comment.text);
      std::string word;
      in >> word;
      std::map<std::string, double> kv;
      std::string tok;
      int id = -1;
      if (word == "transducer") in >> id;
      while (in >> tok) {
        const auto eq = tok.find('=');
        double val = 0;
        if (eq != std::string::npos && parse_number(std::string_view(tok).substr(eq + 1), val)) {
          kv[tok.substr(0, eq)] = val;
        }
      }
      if (word == "stereomap-sonar") {
        if (kv.count("cone_deg")) setup.cone_deg = kv["cone_deg"];
        if (kv.count("min_range_mm")) setup.min_range_mm = kv["min_range_mm"];
        if (kv.count("max_range_mm")) setup.max_range_mm = kv["max_range_mm"];
      } else if (word == "transducer") {
        if (id != static_cast<int>(setup.transducers.size()) || !kv.count("x_mm") ||
            !kv.count("y_mm") || !kv.count("yaw_deg")) {
          return sc->error(comment.line, "transducer line must be \"# transducer " +
                                             std::to_string(setup.transducers.size()) +
                                             " x_mm=.. y_mm=.. yaw_deg=..\"");
        }
        if (setup.transducers.size() >= kMaxSonarTransducers) {
          return sc->error(comment.line, "more than " + std::to_string(kMaxSonarTransducers) +
                                             " transducers (docs/formats.md#limits)");
        }
        for (const std::string key : {"x_mm", "y_mm"}) {
          if (std::abs(kv[key]) > kMaxSonarOffsetMm) {
            std::string text = key + "=" + exact_number_text(kv[key]);
            text += ": a transducer must be within ±" + number_text(kMaxSonarOffsetMm);
            text += " mm of the robot's centre (docs/formats.md#limits)";
            return sc->error(comment.line, text);
          }
        }
        if (std::abs(kv["yaw_deg"]) > 360.0) {
          return sc->error(comment.line, "yaw_deg=" + exact_number_text(kv["yaw_deg"]) +
                                             ": must be in [-360, 360]");
        }
        setup.transducers.push_back({kv["x_mm"], kv["y_mm"], kv["yaw_deg"]});
      }
    }
    const std::vector<std::string>& h = header.fields;
    if (h.size() < 3 || h[0] != "frame" || h[1] != "time_s") {
      return sc->error(header.line, "header must be frame,time_s,s0_mm,...");
    }
    if (!(setup.cone_deg > 0 && setup.cone_deg <= 120)) {
      return Status::error(sname + ": cone_deg=" + number_text(setup.cone_deg) +
                           ": must be in (0, 120]");
    }
    if (!(setup.min_range_mm >= 0 && setup.min_range_mm < setup.max_range_mm &&
          setup.max_range_mm <= kMaxSonarRangeMm)) {
      return Status::error(sname + ": min_range_mm=" + exact_number_text(setup.min_range_mm) +
                           " max_range_mm=" + exact_number_text(setup.max_range_mm) +
                           ": need 0 <= min < max <= " + number_text(kMaxSonarRangeMm) +
                           " (docs/formats.md#limits)");
    }
    if (h.size() - 2 != setup.transducers.size()) {
      return sc->error(header.line, std::to_string(h.size() - 2) + " range columns but " +
                                        std::to_string(setup.transducers.size()) +
                                        " transducer lines");
    }
    for (const CsvRecord& r : sc->records()) {
      const std::vector<std::string>& f = r.fields;
      Status problem = sc->check_fields_match_header(r);
      SonarFrame sf;
      double fi = 0;
      if (problem.is_ok() && (!parse_number(f[0], fi) || !parse_number(f[1], sf.time_s))) {
        problem = sc->error(r.line, "frame and time_s must be finite numbers");
      } else if (problem.is_ok() && !(fi >= 0 && fi <= 1e9 && fi == std::floor(fi))) {
        problem = sc->error(r.line, "frame = " + f[0] + ": must be a frame number, 0..1e9");
      }
      for (std::size_t k = 2; k < f.size() && problem.is_ok(); ++k) {
        const std::string column = "s" + std::to_string(k - 2) + "_mm";
        double range = 0;
        if (!parse_number(f[k], range) || (range < 0 && range != kNoEcho)) {
          problem = sc->field_error(r, k, column, "must be a range in mm or -1 (no echo)");
        } else if (range > setup.max_range_mm) {
          problem = sc->error(r.line, column + " = " + f[k] + ": beyond max_range_mm=" +
                                          number_text(setup.max_range_mm));
        }
        sf.ranges_mm.push_back(range);
      }
      if (!problem.is_ok()) {
        if (r.unterminated && options.truncated_tail == TruncatedTail::kDropAndNote) {
          d.notes_.push_back(sc->error(r.line, "last line is cut short; ignored").message());
          break;
        }
        return problem;
      }
      sf.index = static_cast<int>(fi);
      d.sonar_.push_back(std::move(sf));
    }
    d.sonar_setup_ = setup;
  }
  return d;
}

Expected<StereoPair> Dataset::read_pair(int i) const {
  if (i < 0 || i >= size()) {
    return Status::error(dir_.string() + ": frame " + std::to_string(i) + " out of range [0, " +
                         std::to_string(size()) + ")");
  }
  const int index = frames_[static_cast<std::size_t>(i)].index;
  StereoPair p;
  for (auto [side, dst] : {std::pair{"left", &p.left}, std::pair{"right", &p.right}}) {
    const fs::path path = image_path(side, index);
    auto img = read_gray(path);
    if (!img) return img.status();
    if (img->cols != calib_.image_width || img->rows != calib_.image_height) {
      return Status::error(path.string() + ": is " + std::to_string(img->cols) + "x" +
                           std::to_string(img->rows) + ", calib.yaml says " +
                           std::to_string(calib_.image_width) + "x" +
                           std::to_string(calib_.image_height));
    }
    *dst = *img;
  }
  return p;
}

bool Dataset::has_gt_disparity() const {
  std::error_code ec;
  return !frames_.empty() && fs::exists(image_path("gt/disparity", frames_.front().index), ec);
}

Expected<cv::Mat> Dataset::read_gt_disparity(int i) const {
  if (i < 0 || i >= size()) return Status::error("frame " + std::to_string(i) + " out of range");
  return read_disparity(image_path("gt/disparity", frames_[static_cast<std::size_t>(i)].index));
}

std::optional<fs::path> Dataset::gt_map_yaml() const {
  std::error_code ec;
  const fs::path p = dir_ / "gt" / "map.yaml";
  return fs::exists(p, ec) ? std::optional<fs::path>(p) : std::nullopt;
}

std::optional<fs::path> Dataset::gt_visible_yaml() const {
  std::error_code ec;
  const fs::path p = dir_ / "gt" / "visible.yaml";
  return fs::exists(p, ec) ? std::optional<fs::path>(p) : std::nullopt;
}

}  // namespace stereomap::io
