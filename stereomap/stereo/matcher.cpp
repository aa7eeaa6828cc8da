#include "stereomap/stereo/matcher.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/range.h"
#include "stereomap/stereo/birchfield_tomasi.h"
#include "stereomap/stereo/semi_global.h"

namespace stereomap::stereo {
namespace {

// Run lengths are stored in 16 bits and path costs must stay far from int32 limits; this bound
// is far above any camera a robot carries.
constexpr int kMaxImageSide = 65535;

Status check_range(const std::string& field, int value, int lo, int hi) {
  return check_in("matcher." + field, value, closed(lo, hi));
}

Status check_odd(const std::string& field, int value, int lo, int hi) {
  STEREOMAP_RETURN_IF_ERROR(check_range(field, value, lo, hi));
  if (value % 2 == 0) {
    return Status::error("matcher." + field + " = " + std::to_string(value) + ": must be odd");
  }
  return Status::ok();
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// StereoBM / StereoSGBM write CV_16S disparities with 4 fractional bits and a negative value
// where they have none; we round to whole levels and keep levels 1..D.
void to_levels(const cv::Mat& fixed16, int max_disparity, DisparityView out) {
  for (int y = 0; y < out.height(); ++y) {
    const auto* s = fixed16.ptr<std::int16_t>(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < out.width(); ++x) {
      const int v = s[x];
      const int level = v < 0 ? 0 : (v + 8) >> 4;
      d[x] = level <= max_disparity ? static_cast<std::uint8_t>(level) : std::uint8_t{0};
    }
  }
}

// The same, keeping the fractions: disparity × 16, 0 where there is none or it exceeds D.
void to_sixteenths(const cv::Mat& fixed16, int max_disparity, ImageView<std::uint16_t> out) {
  for (int y = 0; y < out.height(); ++y) {
    const auto* s = fixed16.ptr<std::int16_t>(y);
    std::uint16_t* d = out.row(y);
    for (int x = 0; x < out.width(); ++x) {
      const int v = s[x];
      d[x] = v > 0 && v <= 16 * max_disparity ? static_cast<std::uint16_t>(v) : std::uint16_t{0};
    }
  }
}

}  // namespace

Status ground_truth_sixteenths(const cv::Mat& disparity_px, int max_disparity,
                               ImageView<std::uint16_t> out) {
  if (disparity_px.type() != CV_32FC1) {
    return Status::error("ground-truth disparity: must be one channel of 32-bit float");
  }
  if (disparity_px.cols != out.width() || disparity_px.rows != out.height()) {
    return Status::error("ground-truth disparity is " + std::to_string(disparity_px.cols) + "x" +
                         std::to_string(disparity_px.rows) + ", the images " +
                         std::to_string(out.width()) + "x" + std::to_string(out.height()));
  }
  const float top = static_cast<float>(max_disparity);
  for (int y = 0; y < out.height(); ++y) {
    const float* s = disparity_px.ptr<float>(y);
    std::uint16_t* d = out.row(y);
    for (int x = 0; x < out.width(); ++x) {
      const float v = s[x];
      d[x] = v > 0 && v <= top
                 ? static_cast<std::uint16_t>(std::max(1L, std::lround(v * 16.0f)))
                 : std::uint16_t{0};
    }
  }
  return Status::ok();
}

void sixteenths_to_levels(ImageView<const std::uint16_t> in, int max_disparity, DisparityView out) {
  for (int y = 0; y < out.height(); ++y) {
    const std::uint16_t* s = in.row(y);
    std::uint8_t* d = out.row(y);
    for (int x = 0; x < out.width(); ++x) {
      const int level = (s[x] + 8) >> 4;
      d[x] = s[x] == 0 ? std::uint8_t{0}
                       : static_cast<std::uint8_t>(std::clamp(level, 1, max_disparity));
    }
  }
}

namespace {

// OpenCV's matchers write CV_16S disparity × 16 into fixed16_ (run()); whole levels and
// sixteenths are both read from it.
class OpenCvMatcher : public Matcher {
 public:
  Status compute(GrayView left, GrayView right, DisparityView out) final {
    STEREOMAP_RETURN_IF_ERROR(run(left, right, out.width(), out.height()));
    to_levels(fixed16_, options().max_disparity, out);
    return Status::ok();
  }

  Status compute_subpixel(GrayView left, GrayView right, ImageView<std::uint16_t> out) final {
    STEREOMAP_RETURN_IF_ERROR(run(left, right, out.width(), out.height()));
    to_sixteenths(fixed16_, options().max_disparity, out);
    return Status::ok();
  }

 protected:
  explicit OpenCvMatcher(const MatcherOptions& options) : Matcher(options) {}
  /// The checks and the OpenCV call into fixed16_ (negative = none).
  virtual Status run(GrayView left, GrayView right, int out_width, int out_height) = 0;
  cv::Mat fixed16_;
};

class BirchfieldTomasiMatcher final : public Matcher {
 public:
  explicit BirchfieldTomasiMatcher(const MatcherOptions& options)
      : Matcher(options), bt_(options.max_disparity, options.bt) {}

  Status compute(GrayView left, GrayView right, DisparityView out) override {
    STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out));
    bt_.compute(left, right, out);
    return Status::ok();
  }

 private:
  BirchfieldTomasi bt_;
};

class OpenCvBMMatcher final : public OpenCvMatcher {
 public:
  explicit OpenCvBMMatcher(const MatcherOptions& options) : OpenCvMatcher(options) {
    const auto& o = options.bm;
    bm_ = cv::StereoBM::create(opencv_num_disparities(options.max_disparity), o.block_size);
    bm_->setPreFilterCap(o.pre_filter_cap);
    bm_->setTextureThreshold(o.texture_threshold);
    bm_->setUniquenessRatio(o.uniqueness_ratio);
    bm_->setSpeckleWindowSize(o.speckle_window_size);
    bm_->setSpeckleRange(o.speckle_range);
    bm_->setDisp12MaxDiff(o.disp12_max_diff);
    bm_->setMinDisparity(0);
  }

 private:
  Status run(GrayView left, GrayView right, int out_width, int out_height) override {
    STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out_width, out_height));
    const int block = options().bm.block_size;
    if (block > left.width() || block > left.height()) {
      return Status::error("matcher.bm.block_size = " + std::to_string(block) +
                           ": must not exceed the image size " +
                           size_text(left.width(), left.height()));
    }
    try {
      bm_->compute(as_mat(left), as_mat(right), fixed16_);
    } catch (const cv::Exception& e) {
      return Status::error(std::string("opencv-bm: ") + e.what());
    }
    return Status::ok();
  }

  cv::Ptr<cv::StereoBM> bm_;
};

class OpenCvSGBMMatcher final : public OpenCvMatcher {
 public:
  explicit OpenCvSGBMMatcher(const MatcherOptions& options) : OpenCvMatcher(options) {
    const auto& o = options.sgbm;
    int mode = cv::StereoSGBM::MODE_SGBM;
    if (o.mode == SgbmMode::kEightPaths) mode = cv::StereoSGBM::MODE_HH;
    if (o.mode == SgbmMode::kThreeWay) mode = cv::StereoSGBM::MODE_SGBM_3WAY;
    sgbm_ =
        cv::StereoSGBM::create(0, opencv_num_disparities(options.max_disparity), o.block_size, o.p1,
                               o.p2, o.disp12_max_diff, o.pre_filter_cap, o.uniqueness_ratio,
                               o.speckle_window_size, o.speckle_range, mode);
  }

 private:
  Status run(GrayView left, GrayView right, int out_width, int out_height) override {
    STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out_width, out_height));
    try {
      sgbm_->compute(as_mat(left), as_mat(right), fixed16_);
    } catch (const cv::Exception& e) {
      return Status::error(std::string("opencv-sgbm: ") + e.what());
    }
    return Status::ok();
  }

  cv::Ptr<cv::StereoSGBM> sgbm_;
};

class SemiGlobalMatcher final : public Matcher {
 public:
  explicit SemiGlobalMatcher(const MatcherOptions& options)
      : Matcher(options), sgm_(options.max_disparity, options.sgm) {}

  Status compute(GrayView left, GrayView right, DisparityView out) override {
    STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out));
    STEREOMAP_RETURN_IF_ERROR(check_census(left));
    sixteenths_.resize(left.width(), left.height());
    sgm_.compute(left, right, sixteenths_.view());
    sixteenths_to_levels(sixteenths_.view(), options().max_disparity, out);
    return Status::ok();
  }

  Status compute_subpixel(GrayView left, GrayView right, ImageView<std::uint16_t> out) override {
    STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out.width(), out.height()));
    STEREOMAP_RETURN_IF_ERROR(check_census(left));
    sgm_.compute(left, right, out);
    return Status::ok();
  }

  [[nodiscard]] ConstDisparityView filled() const override { return sgm_.filled(); }

 private:
  Status check_census(GrayView image) const {
    const CensusShape shape = census_shape(options().sgm.census);
    if (shape.width > image.width() || shape.height > image.height()) {
      return Status::error("matcher.sgm.census = " + std::to_string(shape.width) + "x" +
                           std::to_string(shape.height) + ": larger than the image " +
                           size_text(image.width(), image.height()));
    }
    return Status::ok();
  }

  SemiGlobal sgm_;
  Image<std::uint16_t> sixteenths_;
};

}  // namespace

Status validate(const MatcherOptions& o) {
  STEREOMAP_RETURN_IF_ERROR(check_range("max_disparity", o.max_disparity, 1, 255));
  const auto& bt = o.bt;
  STEREOMAP_RETURN_IF_ERROR(check_range("bt.occlusion_penalty", bt.occlusion_penalty, 0, 1000));
  STEREOMAP_RETURN_IF_ERROR(check_range("bt.match_reward", bt.match_reward, 0, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("bt.resist_min_run", bt.resist_min_run, 1, 65535));
  STEREOMAP_RETURN_IF_ERROR(check_range("bt.propagate_min_run", bt.propagate_min_run, 1, 65535));
  STEREOMAP_RETURN_IF_ERROR(
      check_range("bt.overrun_step_min_run", bt.overrun_step_min_run, 1, 65535));
  const auto& bm = o.bm;
  STEREOMAP_RETURN_IF_ERROR(check_odd("bm.block_size", bm.block_size, 5, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("bm.pre_filter_cap", bm.pre_filter_cap, 1, 63));
  STEREOMAP_RETURN_IF_ERROR(check_range("bm.texture_threshold", bm.texture_threshold, 0, 100000));
  STEREOMAP_RETURN_IF_ERROR(check_range("bm.uniqueness_ratio", bm.uniqueness_ratio, 0, 100));
  STEREOMAP_RETURN_IF_ERROR(
      check_range("bm.speckle_window_size", bm.speckle_window_size, 0, 10000));
  STEREOMAP_RETURN_IF_ERROR(check_range("bm.speckle_range", bm.speckle_range, 0, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("bm.disp12_max_diff", bm.disp12_max_diff, -1, 255));
  const auto& sg = o.sgbm;
  STEREOMAP_RETURN_IF_ERROR(check_odd("sgbm.block_size", sg.block_size, 1, 31));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.p1", sg.p1, 0, 100000));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.p2", sg.p2, 1, 100000));
  if (sg.p2 <= sg.p1) {
    return Status::error("matcher.sgbm.p2 = " + std::to_string(sg.p2) +
                         ": must be greater than matcher.sgbm.p1 = " + std::to_string(sg.p1));
  }
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.pre_filter_cap", sg.pre_filter_cap, 1, 63));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.uniqueness_ratio", sg.uniqueness_ratio, 0, 100));
  STEREOMAP_RETURN_IF_ERROR(
      check_range("sgbm.speckle_window_size", sg.speckle_window_size, 0, 10000));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.speckle_range", sg.speckle_range, 0, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgbm.disp12_max_diff", sg.disp12_max_diff, -1, 255));
  const auto& sm = o.sgm;
  if (sm.paths != 4 && sm.paths != 8) {
    return Status::error("matcher.sgm.paths = " + std::to_string(sm.paths) + ": must be 4 or 8");
  }
  STEREOMAP_RETURN_IF_ERROR(
      check_in("matcher.sgm.prefilter_sigma_px", sm.prefilter_sigma_px, closed(0, 5)));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.intensity_weight", sm.intensity_weight, 0, 64));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.intensity_cap", sm.intensity_cap, 0, 190));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.p1", sm.p1, 1, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.p2", sm.p2, 2, 2000));
  if (sm.p2 <= sm.p1) {
    return Status::error("matcher.sgm.p2 = " + std::to_string(sm.p2) +
                         ": must be greater than matcher.sgm.p1 = " + std::to_string(sm.p1));
  }
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.uniqueness_ratio", sm.uniqueness_ratio, 0, 99));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.lr_max_diff", sm.lr_max_diff, -1, 255));
  STEREOMAP_RETURN_IF_ERROR(
      check_range("sgm.speckle_window_size", sm.speckle_window_size, 0, 10000));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.speckle_range_px", sm.speckle_range_px, 0, 255));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.fill_max_width_px", sm.fill_max_width_px, 0, 65535));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.threads", sm.threads, 0, 256));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.memory_mib", sm.memory_mib, 4, 65536));
  STEREOMAP_RETURN_IF_ERROR(check_range("sgm.band_overlap_rows", sm.band_overlap_rows, 0, 1024));
  return Status::ok();
}

std::string_view to_string(MatcherKind kind) {
  switch (kind) {
    case MatcherKind::kBirchfieldTomasi:
      return "bt";
    case MatcherKind::kOpenCvBM:
      return "opencv-bm";
    case MatcherKind::kOpenCvSGBM:
      return "opencv-sgbm";
    case MatcherKind::kSemiGlobal:
      return "sgm";
    case MatcherKind::kGroundTruth:
      return "ground-truth";
  }
  return "?";
}

namespace {
constexpr MatcherKind kMatcherKinds[] = {MatcherKind::kSemiGlobal, MatcherKind::kBirchfieldTomasi,
                                         MatcherKind::kOpenCvBM, MatcherKind::kOpenCvSGBM,
                                         MatcherKind::kGroundTruth};
}  // namespace

std::vector<std::string> matcher_kind_names() {
  std::vector<std::string> names;
  for (const MatcherKind kind : kMatcherKinds) names.emplace_back(to_string(kind));
  return names;
}

Expected<MatcherKind> parse_matcher_kind(std::string_view name) {
  for (const MatcherKind kind : kMatcherKinds) {
    if (name == to_string(kind)) return kind;
  }
  return Status::error("matcher.kind = '" + std::string(name) +
                       "': must be one of sgm, bt, opencv-bm, opencv-sgbm, ground-truth");
}

std::vector<std::string> matcher_preset_names() { return {"birchfield", "thesis"}; }

Expected<MatcherOptions> apply_matcher_preset(std::string_view name, MatcherOptions base) {
  base.kind = MatcherKind::kBirchfieldTomasi;
  base.bt.dissimilarity = DissimilarityMode::kOneSided;
  base.bt.post_processing = BtPostProcessing::kPropagate;
  auto set = [&base](int penalty, int reward, int resist, int propagate, int overrun) {
    base.bt.occlusion_penalty = penalty;
    base.bt.match_reward = reward;
    base.bt.resist_min_run = resist;
    base.bt.propagate_min_run = propagate;
    base.bt.overrun_step_min_run = overrun;
  };
  if (name == "birchfield") {
    // OpenCV 1.x's defaults CV_IDP_BIRCHFIELD_PARAM1..5.
    set(25, 5, 12, 15, 25);
    return base;
  }
  if (name == "thesis") {
    // cvFindStereoCorrespondence(L, R, CV_DISPARITY_BIRCHFIELD, out, 20, 5, 12, 15, 25, 15):
    // the thesis's S_CONST (Table 4.1, appendix C.2), used at 320x240.
    base.max_disparity = 20;
    set(5, 12, 15, 25, 15);
    return base;
  }
  return Status::error("matcher preset '" + std::string(name) +
                       "': unknown; known presets are birchfield, thesis");
}

int opencv_num_disparities(int max_disparity) { return (max_disparity + 15) / 16 * 16; }

Status Matcher::compute_subpixel(GrayView left, GrayView right, ImageView<std::uint16_t> out) {
  STEREOMAP_RETURN_IF_ERROR(check_inputs(left, right, out.width(), out.height()));
  Disparity levels(out.width(), out.height());
  STEREOMAP_RETURN_IF_ERROR(compute(left, right, levels.view()));
  for (int y = 0; y < out.height(); ++y) {
    const std::uint8_t* s = levels.row(y);
    std::uint16_t* d = out.row(y);
    for (int x = 0; x < out.width(); ++x) d[x] = static_cast<std::uint16_t>(s[x] * 16);
  }
  return Status::ok();
}

Status Matcher::check_inputs(GrayView left, GrayView right, DisparityView out) const {
  return check_inputs(left, right, out.width(), out.height());
}

Status Matcher::check_inputs(GrayView left, GrayView right, int out_width, int out_height) const {
  if (left.empty()) return Status::error("left image is empty");
  if (right.empty()) return Status::error("right image is empty");
  if (left.width() != right.width() || left.height() != right.height()) {
    return Status::error("left image is " + size_text(left.width(), left.height()) +
                         " but right image is " + size_text(right.width(), right.height()) +
                         ": sizes must be equal");
  }
  if (out_width != left.width() || out_height != left.height()) {
    return Status::error("disparity output is " + size_text(out_width, out_height) +
                         " but the images are " + size_text(left.width(), left.height()) +
                         ": sizes must be equal");
  }
  if (left.width() > kMaxImageSide || left.height() > kMaxImageSide) {
    return Status::error("image size " + size_text(left.width(), left.height()) +
                         ": width and height must be at most " + std::to_string(kMaxImageSide));
  }
  if (options_.max_disparity >= left.width()) {
    return Status::error("matcher.max_disparity = " + std::to_string(options_.max_disparity) +
                         ": must be below the image width " + std::to_string(left.width()));
  }
  return Status::ok();
}

Expected<std::unique_ptr<Matcher>> create_matcher(const MatcherOptions& options) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  std::unique_ptr<Matcher> m;
  switch (options.kind) {
    case MatcherKind::kBirchfieldTomasi:
      m = std::make_unique<BirchfieldTomasiMatcher>(options);
      break;
    case MatcherKind::kOpenCvBM:
      m = std::make_unique<OpenCvBMMatcher>(options);
      break;
    case MatcherKind::kOpenCvSGBM:
      m = std::make_unique<OpenCvSGBMMatcher>(options);
      break;
    case MatcherKind::kSemiGlobal:
      m = std::make_unique<SemiGlobalMatcher>(options);
      break;
    case MatcherKind::kGroundTruth:
      return Status::error("matcher.kind = ground-truth: not a matcher; it reads a simulated "
                           "data set's gt/disparity, and only `stereomap run` takes it");
  }
  if (!m) return Status::error("matcher.kind: unknown value");
  return m;
}

Expected<cv::Mat> to_gray8(const cv::Mat& image, std::string_view what) {
  const std::string name(what);
  if (image.empty()) return Status::error(name + ": image is empty");
  if (image.depth() != CV_8U) {
    return Status::error(name + ": " + std::to_string(image.elemSize1() * 8) +
                         "-bit image: must be 8-bit");
  }
  cv::Mat gray;
  switch (image.channels()) {
    case 1:
      return image;
    case 3:
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
      return gray;
    case 4:
      cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
      return gray;
    default:
      return Status::error(name + ": " + std::to_string(image.channels()) +
                           " channels: must be 1, 3 or 4");
  }
}

}  // namespace stereomap::stereo
