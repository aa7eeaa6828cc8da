#pragma once
// Stereo matchers behind one interface: our semi-global matcher (census cost, the default), our
// Birchfield–Tomasi dynamic programming (the matcher the thesis used, through OpenCV 1.x's
// cvFindStereoCorrespondence) and OpenCV 4's StereoBM and StereoSGBM as peers. Every matcher
// writes integer disparity levels 0..D, 0 = no estimate, and disparity × 16 (sub-pixel, where the
// matcher has fractions) through compute_subpixel.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/core/status.h"

namespace stereomap::stereo {

/// Which algorithm computes the disparity.
enum class MatcherKind {
  kBirchfieldTomasi,  ///< pixel-to-pixel dynamic programming (Birchfield & Tomasi 1998), "bt"
  kOpenCvBM,          ///< OpenCV's block matcher cv::StereoBM, "opencv-bm"
  kOpenCvSGBM,        ///< OpenCV's semi-global matcher cv::StereoSGBM, "opencv-sgbm"
  kSemiGlobal,        ///< our semi-global matcher (semi_global.h), "sgm"
  /// Not a matcher: the simulator's true disparity (a data set's gt/disparity), the ceiling
  /// every matcher is measured against; "ground-truth". Only pipeline::Pipeline takes it, from
  /// io::StereoFrame::gt_disparity; create_matcher refuses it.
  kGroundTruth,
};

/// How the sampling-insensitive dissimilarity of Birchfield & Tomasi is formed.
enum class DissimilarityMode {
  /// Left pixel against the linearly interpolated right row only, as OpenCV 1.x computed it
  /// (the thesis's parameters were tuned on this).
  kOneSided,
  /// The paper's form: the smaller of left-against-interpolated-right and
  /// right-against-interpolated-left.
  kSymmetric,
};

/// Whether the Birchfield–Tomasi result is refined between rows.
enum class BtPostProcessing {
  kNone,       ///< the per-row dynamic programming result as is
  kPropagate,  ///< outlier fill and propagation of reliable runs along columns, then rows
};

/// The five parameters of cvFindStereoCorrespondence(..., param1..param5), named by what they
/// do; the historical names are given on each field. Defaults: the `birchfield` preset.
struct BirchfieldTomasiOptions {
  /// param1: cost added for each unit occlusion move (a one-level disparity change), in
  /// intensity levels; larger values give fewer, surer discontinuities. Range [0, 1000].
  int occlusion_penalty = 25;
  /// param2: cost subtracted for each match move, in intensity levels; roughly the largest
  /// dissimilarity still expected between two pixels that match. Range [0, 255].
  int match_reward = 5;
  /// param3, "highly reliable region": a pixel of smaller disparity whose run of equal disparity
  /// (vertical, then horizontal) is at least this long stops a propagation. Pixels, [1, 65535].
  int resist_min_run = 12;
  /// param4, "moderately reliable region": a pixel whose run is at least this long, off an
  /// intensity edge and with disparity > 0, propagates its disparity. Pixels, [1, 65535].
  int propagate_min_run = 15;
  /// param5, "slightly reliable region": a propagating pixel whose run is shorter than this
  /// stops at a pixel whose disparity is exactly one level higher (it may not overrun a
  /// one-level step). Pixels, [1, 65535].
  int overrun_step_min_run = 25;
  DissimilarityMode dissimilarity = DissimilarityMode::kOneSided;
  BtPostProcessing post_processing = BtPostProcessing::kPropagate;
};

/// Settings handed to cv::StereoBM (minDisparity is 0). Defaults follow OpenCV's stereo_match
/// sample.
struct OpenCvBMOptions {
  int block_size = 9;             ///< SAD window side in pixels; odd, [5, 255]
  int pre_filter_cap = 31;        ///< clip of the prefiltered image, [1, 63]
  int texture_threshold = 10;     ///< minimum window texture for an estimate, [0, 100000]
  int uniqueness_ratio = 15;      ///< best must beat the second best by this percent, [0, 100]
  int speckle_window_size = 100;  ///< largest speckle (pixels) that is removed; 0 off, [0, 10000]
  int speckle_range = 32;         ///< disparity spread within a speckle, in levels, [0, 255]
  int disp12_max_diff = 1;        ///< left-right check tolerance in levels; -1 off, [-1, 255]
};

/// cv::StereoSGBM's path modes.
enum class SgbmMode {
  kFivePaths,   ///< cv::StereoSGBM::MODE_SGBM (single pass, 5 directions)
  kEightPaths,  ///< cv::StereoSGBM::MODE_HH (full 8 directions, two passes, more memory)
  kThreeWay,    ///< cv::StereoSGBM::MODE_SGBM_3WAY
};

/// Settings handed to cv::StereoSGBM (minDisparity is 0). Defaults follow OpenCV's stereo_match
/// sample for a gray image with block size 3 (P1 = 8·3², P2 = 32·3²).
struct OpenCvSGBMOptions {
  int block_size = 3;             ///< matching window side in pixels; odd, [1, 31]
  int p1 = 72;                    ///< penalty for a ±1 disparity change, [0, 100000]
  int p2 = 288;                   ///< penalty for larger changes; must exceed p1, [1, 100000]
  int pre_filter_cap = 63;        ///< clip of the x-derivative prefilter, [1, 63]
  int uniqueness_ratio = 10;      ///< best must beat the second best by this percent, [0, 100]
  int speckle_window_size = 100;  ///< largest speckle (pixels) that is removed; 0 off, [0, 10000]
  int speckle_range = 32;         ///< disparity spread within a speckle, in levels, [0, 255]
  int disp12_max_diff = 1;        ///< left-right check tolerance in levels; -1 off, [-1, 255]
  SgbmMode mode = SgbmMode::kFivePaths;
};

/// The census window of the semi-global matcher's cost (width × height).
enum class CensusWindow { k5x5, k7x7, k9x7 };

/// How the semi-global matcher's large-jump penalty P2 follows the image.
enum class P2Adaptation {
  kConstant,   ///< P2 everywhere
  kIntensity,  ///< P2 / |ΔI| between the path's neighbours, never below P1 (Hirschmüller 2008)
};

/// Sub-pixel refinement of the winning disparity.
enum class SubpixelMode {
  kNone,      ///< whole levels
  kParabola,  ///< the vertex of the parabola through the aggregated costs at d−1, d, d+1
};

/// Median filter over the disparity image.
enum class MedianMode { kOff, k3x3 };

/// What the semi-global matcher does with pixels it could not measure.
enum class FillMode {
  kNone,        ///< leave them at 0 (no estimate)
  kBackground,  ///< runs along each row take the smaller disparity of their ends
};

/// Settings of our semi-global matcher. Costs are census Hamming distances (0..62 for 9×7), so
/// P1 and P2 are in bits. Defaults: measured on the project's data (docs/accuracy.md).
struct SemiGlobalOptions {
  CensusWindow census = CensusWindow::k9x7;
  /// Gaussian smoothing of both images before the census, sigma in pixels; 0 = off. [0, 5].
  double prefilter_sigma_px = 1.2;
  /// Cost per intensity level of the Birchfield–Tomasi intensity term added to census
  /// (AD-census); 0 = census only. Bits per level, [0, 64].
  int intensity_weight = 4;
  /// Largest intensity term, bits; census bits + cap ≤ 254. [0, 190].
  int intensity_cap = 96;
  int paths = 8;                 ///< aggregation directions: 4 (rows, columns) or 8 (+ diagonals)
  int p1 = 50;                   ///< penalty for a ±1 disparity change, bits, [1, 255]
  int p2 = 700;                  ///< penalty for larger changes, bits, (p1, 2000]
  P2Adaptation p2_adaptation = P2Adaptation::kIntensity;
  int uniqueness_ratio = 5;      ///< best cost × 100 / (100 − r) must not exceed the second best (|Δd| > 1), percent, [0, 99]
  SubpixelMode subpixel = SubpixelMode::kParabola;
  int lr_max_diff = 1;           ///< left–right check tolerance, levels; -1 off, [-1, 255]
  MedianMode median = MedianMode::k3x3;
  int speckle_window_size = 100; ///< largest speckle (pixels) that is removed; 0 off, [0, 10000]
  int speckle_range_px = 2;      ///< disparity spread within a speckle, pixels, [0, 255]
  FillMode fill = FillMode::kBackground;
  int fill_max_width_px = 0;     ///< widest run that is filled, pixels; 0 = any, [0, 65535]
  int threads = 0;               ///< worker threads; 0 = all cores, [0, 256]
  int memory_mib = 60;           ///< working memory; more rows per band when larger, MiB, [4, 65536]
  int band_overlap_rows = 32;    ///< rows a band's vertical paths start above and below it, [0, 1024]
};

/// Everything a matcher needs. Defaults: the `birchfield` preset with D = 64.
struct MatcherOptions {
  MatcherKind kind = MatcherKind::kBirchfieldTomasi;
  /// D: the largest disparity searched, in pixels; levels 0..D are written. [1, 255] and below
  /// the image width. The OpenCV matchers get numDisparities = D rounded up to a multiple of 16
  /// (their rule) and search levels 0..numDisparities-1, so with D a multiple of 16 level D
  /// itself is not searched; results above D are dropped.
  int max_disparity = 64;
  BirchfieldTomasiOptions bt;
  OpenCvBMOptions bm;
  OpenCvSGBMOptions sgbm;
  SemiGlobalOptions sgm;
};

/// Checks every field; the message names the field, its value and the rule, e.g.
/// "matcher.max_disparity = 0: must be in [1, 255]".
[[nodiscard]] Status validate(const MatcherOptions& options);

/// The names accepted by parse_matcher_kind: "bt", "opencv-bm", "opencv-sgbm", "sgm",
/// "ground-truth".
std::string_view to_string(MatcherKind kind);
Expected<MatcherKind> parse_matcher_kind(std::string_view name);

/// Those names, in the order the errors and the help list them.
std::vector<std::string> matcher_kind_names();

/// Preset names: "birchfield" (OpenCV 1.x's defaults 25, 5, 12, 15, 25; D unchanged) and
/// "thesis" (the thesis's constant signature S_CONST, Table 4.1: D = 20, 5, 12, 15, 25).
std::vector<std::string> matcher_preset_names();
/// Applies preset `name` to `base` (kind becomes bt; other settings are kept). Unknown names
/// are an error that lists the known ones.
Expected<MatcherOptions> apply_matcher_preset(std::string_view name, MatcherOptions base = {});

/// Whole levels from disparity × 16, rounded and kept in [1, max_disparity]; 0 stays 0 (no
/// estimate).
void sixteenths_to_levels(ImageView<const std::uint16_t> in, int max_disparity, DisparityView out);

/// Disparity × 16 from a true disparity in pixels (CV_32F, 0 = unknown), as a matcher searching
/// 1..max_disparity would report it: rounded to a sixteenth, 0 where unknown, not finite or
/// beyond max_disparity. Fails when the sizes differ or the type is not CV_32FC1.
[[nodiscard]] Status ground_truth_sixteenths(const cv::Mat& disparity_px, int max_disparity,
                                             ImageView<std::uint16_t> out);

/// The number of disparities an OpenCV matcher searches for `max_disparity` (a multiple of 16).
int opencv_num_disparities(int max_disparity);

/// A stereo matcher that owns its scratch memory: buffers are sized on the first image size and
/// reused while the size stays the same. Not thread-safe: use one matcher per thread.
class Matcher {
 public:
  virtual ~Matcher() = default;
  Matcher(const Matcher&) = delete;
  Matcher& operator=(const Matcher&) = delete;

  /// Matches a rectified pair (8-bit gray, equal sizes, width > D) and writes one level 0..D
  /// per pixel of `out` (same size), 0 = no estimate. Bad sizes are an error, never a crash.
  virtual Status compute(GrayView left, GrayView right, DisparityView out) = 0;

  /// As compute(), but writes disparity × 16 (0 = no estimate): the matcher's fractions where it
  /// has them (sgm, opencv-bm, opencv-sgbm), whole levels × 16 for bt.
  virtual Status compute_subpixel(GrayView left, GrayView right,
                                  ImageView<std::uint16_t> out);

  /// 1 where the last compute() filled a pixel instead of measuring it (sgm with fill); empty for
  /// matchers that do not fill.
  [[nodiscard]] virtual ConstDisparityView filled() const { return {}; }

  [[nodiscard]] const MatcherOptions& options() const { return options_; }

 protected:
  explicit Matcher(MatcherOptions options) : options_(std::move(options)) {}
  /// The size checks every compute() starts with (sizes equal, non-empty, D < width).
  [[nodiscard]] Status check_inputs(GrayView left, GrayView right, DisparityView out) const;
  [[nodiscard]] Status check_inputs(GrayView left, GrayView right, int out_width,
                                    int out_height) const;

 private:
  MatcherOptions options_;
};

/// Validates `options` and makes the matcher it names.
Expected<std::unique_ptr<Matcher>> create_matcher(const MatcherOptions& options);

/// An 8-bit single-channel copy or view of `image`: gray is passed through, 3- or 4-channel
/// 8-bit (BGR/BGRA) is converted; other depths are an error naming `what`.
Expected<cv::Mat> to_gray8(const cv::Mat& image, std::string_view what);

}  // namespace stereomap::stereo
