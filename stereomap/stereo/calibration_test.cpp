#include "stereomap/stereo/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/core/test_status.h"

namespace stereomap::stereo {
namespace {

StereoCalibrationOptions doc_options() {
  StereoCalibrationOptions o;
  o.board = {9, 6, 25.0};  // opencv-doc's board; its square size is not published, 25 mm nominal
  return o;
}

bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

// The opencv-doc chessboard pairs (left01..left14, right01..right14; pair 10 is absent), with
// corners detected once for every test that uses them.
const std::vector<ViewCorners>& doc_views() {
  static const std::vector<ViewCorners> views = [] {
    std::vector<ViewCorners> out;
    for (int i = 1; i <= 14; ++i) {
      char l[32], r[32];
      std::snprintf(l, sizeof l, "left%02d.jpg", i);
      std::snprintf(r, sizeof r, "right%02d.jpg", i);
      const cv::Mat left = cv::imread(std::string(STEREOMAP_OPENCV_DATA) + "/" + l,
                                      cv::IMREAD_GRAYSCALE);
      const cv::Mat right = cv::imread(std::string(STEREOMAP_OPENCV_DATA) + "/" + r,
                                       cv::IMREAD_GRAYSCALE);
      if (left.empty() || right.empty()) continue;  // pair 10 is not shipped
      auto v = detect_view(l, left, right, doc_options());
      if (v) out.push_back(std::move(*v));
    }
    return out;
  }();
  return views;
}

// ---------------------------------------------------------------------------------------------
// The opencv-doc pairs. Thresholds: docs/calibration.md (measured 0.215 px RMS, epipolar mean
// 0.127 px and max 0.683 px with the default options).

TEST(CalibrateDocPairs, AllThirteenViewsAreUsable) {
  const auto& views = doc_views();
  ASSERT_EQ(views.size(), 13u);
  for (const ViewCorners& v : views) {
    EXPECT_TRUE(v.usable()) << v.name << ": " << to_string(v.status);
    EXPECT_EQ(v.left.size(), 54u);
    EXPECT_EQ(v.left_size, cv::Size(640, 480));
  }
}

TEST(CalibrateDocPairs, RmsAndEpipolarErrorUnderMeasuredThresholds) {
  auto r = calibrate_stereo(doc_views(), doc_options());
  ASSERT_TRUE(r.has_value()) << r.status().message();
  const CalibrationReport& rep = r->report;
  std::printf("measured: rms %.4f px, left %.4f, right %.4f, baseline %.3f mm, epipolar mean "
              "%.4f px, max %.4f px\n",
              rep.rms_px, rep.left_rms_px, rep.right_rms_px, rep.baseline_mm,
              rep.epipolar_mean_px, rep.epipolar_max_px);
  EXPECT_LT(rep.rms_px, 0.25);
  EXPECT_GT(rep.rms_px, 0.0);
  EXPECT_LT(rep.epipolar_mean_px, 0.15);
  EXPECT_LT(rep.epipolar_max_px, 0.8);
  EXPECT_EQ(rep.views.size(), 13u);
  EXPECT_TRUE(rep.rejected.empty());
  for (const ViewError& v : rep.views) {
    EXPECT_LT(v.left_rms_px, 0.35) << v.name;
    EXPECT_LT(v.right_rms_px, 0.35) << v.name;
  }
  // The result is a complete raw calibration whose rig comes from P1/P2.
  const Calibration& c = r->calibration;
  EXPECT_TRUE(validate(c).is_ok());
  EXPECT_FALSE(c.rectified);
  EXPECT_DOUBLE_EQ(c.rms_px, rep.rms_px);
  EXPECT_EQ(c.D1.cols, 5);
  EXPECT_DOUBLE_EQ(c.rig().intrinsics.fx, c.P1.at<double>(0, 0));
  EXPECT_NEAR(c.baseline_mm, rep.baseline_mm, 1e-6);
  // A side-by-side rig: the right camera sits on the left one's +x axis.
  EXPECT_LT(c.T.at<double>(0), 0.0);
  EXPECT_GT(std::abs(c.T.at<double>(0)), 10 * std::abs(c.T.at<double>(1)));
}

TEST(CalibrateDocPairs, BaselineStableWhenOneViewIsDropped) {
  const auto& all = doc_views();
  auto full = calibrate_stereo(all, doc_options());
  ASSERT_TRUE(full.has_value()) << full.status().message();
  const cv::Vec3d t_full(full->calibration.T);
  double worst_angle_deg = 0.0, worst_rel = 0.0;
  for (std::size_t drop = 0; drop < all.size(); ++drop) {
    std::vector<ViewCorners> subset;
    for (std::size_t i = 0; i < all.size(); ++i)
      if (i != drop) subset.push_back(all[i]);
    auto r = calibrate_stereo(subset, doc_options());
    ASSERT_TRUE(r.has_value()) << "without " << all[drop].name << ": " << r.status().message();
    const cv::Vec3d t(r->calibration.T);
    const double cosine = t.dot(t_full) / (cv::norm(t) * cv::norm(t_full));
    const double angle_deg = std::acos(std::min(1.0, cosine)) * 180.0 / kPi;
    const double rel = std::abs(cv::norm(t) - cv::norm(t_full)) / cv::norm(t_full);
    worst_angle_deg = std::max(worst_angle_deg, angle_deg);
    worst_rel = std::max(worst_rel, rel);
    EXPECT_LT(angle_deg, 0.2) << "without " << all[drop].name;
    EXPECT_LT(rel, 0.0012) << "without " << all[drop].name;
  }
  std::printf("measured: leave-one-out worst baseline direction change %.4f deg, worst length "
              "change %.4f %%\n",
              worst_angle_deg, 100 * worst_rel);
}

TEST(CalibrateDocPairs, ScalesWithTheSquareSize) {
  StereoCalibrationOptions o = doc_options();
  auto a = calibrate_stereo(doc_views(), o);
  o.board.square_mm = 50.0;
  auto b = calibrate_stereo(doc_views(), o);
  ASSERT_TRUE(a.has_value() && b.has_value());
  EXPECT_NEAR(b->report.baseline_mm, 2 * a->report.baseline_mm, 1e-6 * a->report.baseline_mm);
  EXPECT_NEAR(b->calibration.rig().intrinsics.fx, a->calibration.rig().intrinsics.fx, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// A synthetic rig: a known board projected through known intrinsics and extrinsics.

struct SyntheticRig {
  cv::Mat K1, D1, K2, D2, R, T;
  cv::Size size{640, 480};
};

SyntheticRig make_rig() {
  SyntheticRig rig;
  rig.K1 = (cv::Mat_<double>(3, 3) << 520, 0, 322, 0, 518, 241, 0, 0, 1);
  rig.K2 = (cv::Mat_<double>(3, 3) << 530, 0, 316, 0, 529, 238, 0, 0, 1);
  rig.D1 = (cv::Mat_<double>(1, 5) << -0.25, 0.08, 0.001, -0.0005, 0.0);
  rig.D2 = (cv::Mat_<double>(1, 5) << -0.22, 0.06, -0.0008, 0.0004, 0.0);
  const cv::Vec3d rvec(0.01, -0.02, 0.005);
  cv::Rodrigues(rvec, rig.R);
  rig.T = (cv::Mat_<double>(3, 1) << -80.0, 0.6, -1.2);
  return rig;
}

// Views of a 9x6 board (25 mm) at 0.4-0.9 m in varied poses, every corner inside both images,
// with Gaussian corner noise of `noise_px`. Seeded, so every run sees the same views.
std::vector<ViewCorners> synthetic_views(const SyntheticRig& rig, const ChessboardOptions& board,
                                         int count, double noise_px, unsigned seed,
                                         bool swap_sides = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  const std::vector<cv::Point3f> obj = board_points(board);
  const cv::Point3d centre((board.inner_columns - 1) * board.square_mm / 2,
                           (board.inner_rows - 1) * board.square_mm / 2, 0);
  std::vector<ViewCorners> views;
  while (static_cast<int>(views.size()) < count) {
    const cv::Vec3d rvec(0.5 * u(rng), 0.5 * u(rng), 0.3 * u(rng));
    cv::Mat Rb;
    cv::Rodrigues(rvec, Rb);
    const double z = 650 + 250 * u(rng);
    const cv::Mat c = (cv::Mat_<double>(3, 1) << 120 * u(rng), 80 * u(rng), z);
    const cv::Mat tvec = c - Rb * cv::Mat(centre);
    const cv::Mat r_right = rig.R * Rb;
    const cv::Mat t_right = rig.R * tvec + rig.T;
    cv::Mat rvec_right;
    cv::Rodrigues(r_right, rvec_right);
    std::vector<cv::Point2f> l, r;
    cv::projectPoints(obj, cv::Mat(rvec), tvec, rig.K1, rig.D1, l);
    cv::projectPoints(obj, rvec_right, t_right, rig.K2, rig.D2, r);
    const auto inside = [&](const std::vector<cv::Point2f>& pts) {
      for (const auto& p : pts)
        if (p.x < 10 || p.y < 10 || p.x > static_cast<float>(rig.size.width - 10) ||
            p.y > static_cast<float>(rig.size.height - 10))
          return false;
      return true;
    };
    if (!inside(l) || !inside(r)) continue;
    for (auto* pts : {&l, &r})
      for (auto& p : *pts) {
        p.x += static_cast<float>(noise(rng));
        p.y += static_cast<float>(noise(rng));
      }
    ViewCorners v;
    v.name = "synthetic" + std::to_string(views.size());
    v.left_size = v.right_size = rig.size;
    v.left = swap_sides ? r : l;
    v.right = swap_sides ? l : r;
    v.status = ViewStatus::kUsable;
    views.push_back(std::move(v));
  }
  return views;
}

double rotation_angle_deg(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat rvec;
  cv::Rodrigues(a * b.t(), rvec);
  return cv::norm(rvec) * 180.0 / kPi;
}

TEST(CalibrateSynthetic, RecoversAKnownRigFromExactCorners) {
  const SyntheticRig rig = make_rig();
  StereoCalibrationOptions o = doc_options();
  auto r = calibrate_stereo(synthetic_views(rig, o.board, 15, 0.0, 1), o);
  ASSERT_TRUE(r.has_value()) << r.status().message();
  const Calibration& c = r->calibration;
  const double k_err =
      std::max(cv::norm(c.K1, rig.K1, cv::NORM_INF), cv::norm(c.K2, rig.K2, cv::NORM_INF));
  const double d_err =
      std::max(cv::norm(c.D1, rig.D1, cv::NORM_INF), cv::norm(c.D2, rig.D2, cv::NORM_INF));
  const double r_err = cv::norm(c.R, rig.R, cv::NORM_INF);
  const double t_err = cv::norm(c.T, rig.T, cv::NORM_INF);
  std::printf("measured (exact corners): rms %.1e px, K %.1e px, D %.1e, R %.1e, T %.1e mm, "
              "epipolar max %.1e px\n",
              r->report.rms_px, k_err, d_err, r_err, t_err, r->report.epipolar_max_px);
  EXPECT_LT(r->report.rms_px, 1e-4);
  EXPECT_LT(k_err, 1e-3);
  EXPECT_LT(d_err, 1e-5);
  EXPECT_LT(r_err, 1e-6);
  EXPECT_LT(t_err, 1e-4);
  EXPECT_LT(r->report.epipolar_max_px, 3e-4);
}

// 20 views with 0.1 px corner noise, 30 seeds. Tolerances: the worst errors measured over the
// seeds (printed; docs/calibration.md) with a margin of about 1.5.
TEST(CalibrateSynthetic, RecoversAKnownRigFromNoisyCorners) {
  const SyntheticRig rig = make_rig();
  StereoCalibrationOptions o = doc_options();
  double worst_f = 0, worst_pp = 0, worst_k1 = 0, worst_angle = 0, worst_t = 0, worst_b = 0;
  double worst_epi = 0, min_rms = 1e9, max_rms = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    auto r = calibrate_stereo(synthetic_views(rig, o.board, 20, 0.1, seed), o);
    ASSERT_TRUE(r.has_value()) << r.status().message();
    const Calibration& c = r->calibration;
    const double f_err = std::max(std::abs(c.K1.at<double>(0, 0) - 520) / 520,
                                  std::abs(c.K2.at<double>(0, 0) - 530) / 530);
    const double pp_err = std::max(cv::norm(c.K1.col(2) - rig.K1.col(2)),
                                   cv::norm(c.K2.col(2) - rig.K2.col(2)));
    const double k1_err = std::max(std::abs(c.D1.at<double>(0, 0) - rig.D1.at<double>(0, 0)),
                                   std::abs(c.D2.at<double>(0, 0) - rig.D2.at<double>(0, 0)));
    const double angle = rotation_angle_deg(c.R, rig.R);
    const double t_err = cv::norm(c.T, rig.T);
    const double b_err = std::abs(cv::norm(c.T) - cv::norm(rig.T));
    // The noise we added and no more: OpenCV's RMS is of the 2D error, sigma * sqrt(2).
    EXPECT_NEAR(r->report.rms_px, 0.1 * std::sqrt(2.0), 0.01);
    EXPECT_LT(f_err, 0.0036);
    EXPECT_LT(pp_err, 3.5);
    EXPECT_LT(k1_err, 0.011);
    EXPECT_LT(angle, 0.35);
    EXPECT_LT(t_err, 0.75);
    EXPECT_LT(b_err, 0.11);
    EXPECT_LT(r->report.epipolar_max_px, 0.9);
    worst_f = std::max(worst_f, f_err);
    worst_pp = std::max(worst_pp, pp_err);
    worst_k1 = std::max(worst_k1, k1_err);
    worst_angle = std::max(worst_angle, angle);
    worst_t = std::max(worst_t, t_err);
    worst_b = std::max(worst_b, b_err);
    worst_epi = std::max(worst_epi, r->report.epipolar_max_px);
    min_rms = std::min(min_rms, r->report.rms_px);
    max_rms = std::max(max_rms, r->report.rms_px);
  }
  std::printf("measured (worst of 30 seeds): rms %.4f..%.4f px, focal %.3f %%, principal point "
              "%.2f px, k1 %.4f, rotation %.3f deg, T %.3f mm, |T| %.3f mm, epipolar max "
              "%.3f px\n",
              min_rms, max_rms, 100 * worst_f, worst_pp, worst_k1, worst_angle, worst_t, worst_b,
              worst_epi);
}

// Regression: with k3 free (brown5), this seed's views fit a k3 that bends the lens model far
// beyond the corners, and stereoRectify returned f = 10666 px with the principal point outside
// the image. Such a calibration must be refused, not written.
TEST(CalibrateSynthetic, DegenerateRectificationIsRefused) {
  const SyntheticRig rig = make_rig();
  StereoCalibrationOptions o = doc_options();
  o.distortion = DistortionModel::kBrown5;
  const auto views = synthetic_views(rig, o.board, 20, 0.1, 8);
  auto r = calibrate_stereo(views, o);
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(contains(r.status().message(), "rectification is degenerate (rectified f = "))
      << r.status().message();
  // The default model calibrates the same views.
  o.distortion = DistortionModel::kBrown4;
  auto ok = calibrate_stereo(views, o);
  ASSERT_TRUE(ok.has_value()) << ok.status().message();
}

TEST(CalibrateSynthetic, SwappedCamerasAreAnError) {
  const SyntheticRig rig = make_rig();
  StereoCalibrationOptions o = doc_options();
  auto r = calibrate_stereo(synthetic_views(rig, o.board, 8, 0.0, 3, /*swap_sides=*/true), o);
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(contains(r.status().message(), "swap the left and right")) << r.status().message();
}

TEST(CalibrateSynthetic, VerticalRigIsAnError) {
  SyntheticRig rig = make_rig();
  rig.T = (cv::Mat_<double>(3, 1) << -2.0, 80.0, 0.0);
  StereoCalibrationOptions o = doc_options();
  auto r = calibrate_stereo(synthetic_views(rig, o.board, 8, 0.0, 4), o);
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(contains(r.status().message(), "stacked vertically")) << r.status().message();
}

// ---------------------------------------------------------------------------------------------
// Views, rejections and validation.

TEST(DetectView, ReportsWhichSideHasNoBoard) {
  const cv::Mat board = cv::imread(std::string(STEREOMAP_OPENCV_DATA) + "/left01.jpg",
                                   cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(board.empty());
  const cv::Mat blank(board.size(), CV_8UC1, cv::Scalar(128));
  auto right_missing = detect_view("a", board, blank, doc_options());
  ASSERT_TRUE(right_missing.has_value());
  EXPECT_EQ(right_missing->status, ViewStatus::kRightNotFound);
  EXPECT_TRUE(right_missing->left.empty());
  auto left_missing = detect_view("b", blank, board, doc_options());
  ASSERT_TRUE(left_missing.has_value());
  EXPECT_EQ(left_missing->status, ViewStatus::kLeftNotFound);
  auto both = detect_view("c", blank, blank, doc_options());
  ASSERT_TRUE(both.has_value());
  EXPECT_EQ(both->status, ViewStatus::kBothNotFound);
  // Colour input is accepted and finds the same corners as gray.
  cv::Mat bgr;
  cv::cvtColor(board, bgr, cv::COLOR_GRAY2BGR);
  auto gray = detect_view("d", board, board, doc_options());
  auto colour = detect_view("e", bgr, bgr, doc_options());
  ASSERT_TRUE(gray.has_value() && colour.has_value());
  ASSERT_TRUE(colour->usable());
  EXPECT_EQ(colour->left, gray->left);
}

TEST(DetectView, BadImagesAreErrors) {
  const cv::Mat ok(480, 640, CV_8UC1, cv::Scalar(0));
  auto empty = detect_view("a", cv::Mat(), ok, doc_options());
  ASSERT_FALSE(empty.has_value());
  EXPECT_TRUE(contains(empty.status().message(), "left image: empty"));
  auto wrong_type = detect_view("a", ok, cv::Mat(480, 640, CV_32FC1), doc_options());
  ASSERT_FALSE(wrong_type.has_value());
  EXPECT_TRUE(contains(wrong_type.status().message(), "right image: must be 8-bit"));
}

// Putting the right image's corners in reverse order must be undone: the detector may start
// from either end of the board.
TEST(DetectView, RightCornerOrderMatchesLeft) {
  const auto& v = doc_views().front();
  ASSERT_TRUE(v.usable());
  const cv::Point2f dl = v.left.back() - v.left.front();
  const cv::Point2f dr = v.right.back() - v.right.front();
  EXPECT_GT(dl.dot(dr), 0.0f);
  // Corner k is the same board corner in both images: a side-by-side rig puts it on about the
  // same row (the raw images are not rectified, so within a few pixels).
  for (std::size_t k = 0; k < v.left.size(); ++k) {
    EXPECT_LT(std::abs(v.left[k].y - v.right[k].y), 25.0f) << k;
  }
}

TEST(CalibrateStereo, TooFewUsableViewsNamesTheRejected) {
  std::vector<ViewCorners> views(doc_views().begin(), doc_views().begin() + 4);
  ViewCorners bad;
  bad.name = "left99.jpg + right99.jpg";
  bad.left_size = bad.right_size = cv::Size(640, 480);
  bad.status = ViewStatus::kRightNotFound;
  views.push_back(bad);
  auto r = calibrate_stereo(views, doc_options());
  ASSERT_FALSE(r.has_value());
  const std::string m = r.status().message();
  EXPECT_TRUE(contains(m, "4 usable views of 5, need at least 5")) << m;
  EXPECT_TRUE(contains(m, "left99.jpg + right99.jpg (board not found in the right image)")) << m;
  // With a fifth good view it calibrates, and the rejected view is reported.
  views.push_back(doc_views()[4]);
  auto ok = calibrate_stereo(views, doc_options());
  ASSERT_TRUE(ok.has_value()) << ok.status().message();
  ASSERT_EQ(ok->report.rejected.size(), 1u);
  EXPECT_EQ(ok->report.rejected[0].first, "left99.jpg + right99.jpg");
  EXPECT_EQ(ok->report.views.size(), 5u);
  EXPECT_TRUE(calibrate_stereo({}, doc_options()).status().message() == "no views given");
}

TEST(CalibrateStereo, MixedImageSizesAreAnError) {
  std::vector<ViewCorners> views = doc_views();
  views[3].right_size = cv::Size(320, 240);
  auto r = calibrate_stereo(views, doc_options());
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(contains(r.status().message(), "view " + views[3].name +
                                                 ": right image is 320x240, but view " +
                                                 views[0].name + "'s left image is 640x480"))
      << r.status().message();
}

TEST(CalibrateStereo, CornerCountMustMatchTheBoard) {
  std::vector<ViewCorners> views = doc_views();
  views[2].left.pop_back();
  auto r = calibrate_stereo(views, doc_options());
  ASSERT_FALSE(r.has_value());
  EXPECT_TRUE(contains(r.status().message(), "53 left and 54 right corners, the 9x6 board has 54"))
      << r.status().message();
}

TEST(CalibrationOptions, ValidateNamesFieldAndRule) {
  StereoCalibrationOptions o = doc_options();
  EXPECT_TRUE(validate(o).is_ok());
  o.board.square_mm = 0;
  EXPECT_EQ(validate(o).message(), "board.square_mm = 0.000000: must be in (0, 10000]");
  o = doc_options();
  o.board.square_mm = NAN;
  EXPECT_FALSE(validate(o).is_ok());
  o = doc_options();
  o.board.inner_rows = 1;
  EXPECT_EQ(validate(o).message(), "board.inner_rows = 1: must be in [2, 64]");
  o = doc_options();
  o.board.inner_columns = 6;
  EXPECT_TRUE(contains(validate(o).message(), "columns and rows must differ"));
  o = doc_options();
  o.alpha = 1.5;
  EXPECT_TRUE(contains(validate(o).message(), "alpha = 1.5"));
  o = doc_options();
  o.corner_window_px = 1;
  EXPECT_EQ(validate(o).message(), "corner_window_px = 1: must be in [2, 30]");
  o = doc_options();
  o.min_views = 4;
  EXPECT_EQ(validate(o).message(), "min_views = 4: must be in [5, 10000]");
  // The calibration itself refuses invalid options.
  EXPECT_FALSE(calibrate_stereo(doc_views(), o).has_value());
}

TEST(CalibrationOptions, ParseBoardSize) {
  ChessboardOptions b{2, 3, 30.0};
  ASSERT_TRUE(parse_board_size("9x6", b).is_ok());
  EXPECT_EQ(b.inner_columns, 9);
  EXPECT_EQ(b.inner_rows, 6);
  EXPECT_EQ(b.square_mm, 30.0);  // kept
  ASSERT_TRUE(parse_board_size("11X8", b).is_ok());
  EXPECT_EQ(b.inner_columns, 11);
  for (const char* bad : {"", "9", "9x", "x6", "9*6", "9x6x2", " 9x6", "9x6 ", "-9x6", "ninexsix",
                          "9.5x6"}) {
    ChessboardOptions keep{9, 6, 25.0};
    Status st = parse_board_size(bad, keep);
    ASSERT_FALSE(st.is_ok()) << "'" << bad << "'";
    EXPECT_EQ(st.message(), "board size '" + std::string(bad) +
                                "': expected COLSxROWS counts of inner corners, e.g. 9x6");
    EXPECT_EQ(keep.inner_columns, 9);  // untouched on error
  }
  Status range = parse_board_size("1x6", b);
  EXPECT_EQ(range.message(), "board size '1x6': board.inner_columns = 1: must be in [2, 64]");
  Status square = parse_board_size("7x7", b);
  EXPECT_TRUE(contains(square.message(), "columns and rows must differ")) << square.message();
  EXPECT_FALSE(parse_board_size("99999999999x6", b).is_ok());
}

TEST(CalibrationOptions, DistortionModelNames) {
  EXPECT_TRUE(names_round_trip({DistortionModel::kRadial2, DistortionModel::kBrown4,
                                DistortionModel::kBrown5, DistortionModel::kRational8},
                               parse_distortion_model));
  EXPECT_EQ(error_message(parse_distortion_model("fisheye")),
            "distortion model 'fisheye': must be one of radial2, brown4, brown5, rational8");
}

TEST(CalibrationOptions, EveryModelFitsItsCoefficientCount) {
  for (auto [model, count] : {std::pair{DistortionModel::kRadial2, 5},
                              std::pair{DistortionModel::kBrown4, 5},
                              std::pair{DistortionModel::kBrown5, 5},
                              std::pair{DistortionModel::kRational8, 8}}) {
    StereoCalibrationOptions o = doc_options();
    o.distortion = model;
    auto r = calibrate_stereo(doc_views(), o);
    ASSERT_TRUE(r.has_value()) << to_string(model) << ": " << r.status().message();
    EXPECT_EQ(r->calibration.D1.cols, count) << to_string(model);
    // The coefficients a model leaves out stay at zero: p1, p2 and k3 for radial2, k3 for
    // brown4.
    if (model == DistortionModel::kRadial2) {
      for (int i : {2, 3}) EXPECT_EQ(r->calibration.D1.at<double>(0, i), 0.0);
    }
    if (model == DistortionModel::kRadial2 || model == DistortionModel::kBrown4) {
      EXPECT_EQ(r->calibration.D1.at<double>(0, 4), 0.0);
      EXPECT_EQ(r->calibration.D2.at<double>(0, 4), 0.0);
    } else {
      EXPECT_NE(r->calibration.D1.at<double>(0, 4), 0.0);
    }
  }
}


}  // namespace
}  // namespace stereomap::stereo
