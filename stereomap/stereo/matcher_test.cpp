#include "stereomap/stereo/matcher.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/test_status.h"

namespace stereomap::stereo {
namespace {

using Gray = Image<std::uint8_t>;

// ---------------------------------------------------------------------------------------------
// validate(): one case per rule, each a test of its own
// ---------------------------------------------------------------------------------------------

struct BadOption {
  std::string name;
  std::function<void(MatcherOptions&)> change;
  std::string message;
};

class ValidateRejects : public ::testing::TestWithParam<BadOption> {};

TEST_P(ValidateRejects, NamesFieldValueAndRule) {
  MatcherOptions o;
  ASSERT_TRUE(validate(o).is_ok()) << "defaults must be valid";
  GetParam().change(o);
  const Status st = validate(o);
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), GetParam().message);
  auto m = create_matcher(o);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.status().message(), GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    AllRules, ValidateRejects,
    ::testing::Values(
        BadOption{"MaxDisparityZero", [](MatcherOptions& o) { o.max_disparity = 0; },
                  "matcher.max_disparity = 0: must be in [1, 255]"},
        BadOption{"MaxDisparityAbove255", [](MatcherOptions& o) { o.max_disparity = 256; },
                  "matcher.max_disparity = 256: must be in [1, 255]"},
        BadOption{"OcclusionPenaltyNegative",
                  [](MatcherOptions& o) { o.bt.occlusion_penalty = -1; },
                  "matcher.bt.occlusion_penalty = -1: must be in [0, 1000]"},
        BadOption{"OcclusionPenaltyHuge", [](MatcherOptions& o) { o.bt.occlusion_penalty = 1001; },
                  "matcher.bt.occlusion_penalty = 1001: must be in [0, 1000]"},
        BadOption{"MatchRewardNegative", [](MatcherOptions& o) { o.bt.match_reward = -3; },
                  "matcher.bt.match_reward = -3: must be in [0, 255]"},
        BadOption{"MatchRewardHuge", [](MatcherOptions& o) { o.bt.match_reward = 256; },
                  "matcher.bt.match_reward = 256: must be in [0, 255]"},
        BadOption{"ResistMinRunZero", [](MatcherOptions& o) { o.bt.resist_min_run = 0; },
                  "matcher.bt.resist_min_run = 0: must be in [1, 65535]"},
        BadOption{"PropagateMinRunZero", [](MatcherOptions& o) { o.bt.propagate_min_run = 0; },
                  "matcher.bt.propagate_min_run = 0: must be in [1, 65535]"},
        BadOption{"OverrunStepMinRunHuge",
                  [](MatcherOptions& o) { o.bt.overrun_step_min_run = 70000; },
                  "matcher.bt.overrun_step_min_run = 70000: must be in [1, 65535]"},
        BadOption{"SgmIntensityCap", [](MatcherOptions& o) { o.sgm.intensity_cap = 191; },
                  "matcher.sgm.intensity_cap = 191: must be in [0, 190]"},
        BadOption{"SgmPaths", [](MatcherOptions& o) { o.sgm.paths = 6; },
                  "matcher.sgm.paths = 6: must be 4 or 8"},
        BadOption{"SgmP1AboveP2",
                  [](MatcherOptions& o) {
                    o.sgm.p1 = 50;
                    o.sgm.p2 = 40;
                  },
                  "matcher.sgm.p2 = 40: must be greater than matcher.sgm.p1 = 50"},
        BadOption{"SgmP2Huge", [](MatcherOptions& o) { o.sgm.p2 = 2001; },
                  "matcher.sgm.p2 = 2001: must be in [2, 2000]"},
        BadOption{"SgmP1Zero", [](MatcherOptions& o) { o.sgm.p1 = 0; },
                  "matcher.sgm.p1 = 0: must be in [1, 255]"},
        BadOption{"SgmUniqueness", [](MatcherOptions& o) { o.sgm.uniqueness_ratio = 100; },
                  "matcher.sgm.uniqueness_ratio = 100: must be in [0, 99]"},
        BadOption{"SgmLrDiff", [](MatcherOptions& o) { o.sgm.lr_max_diff = -2; },
                  "matcher.sgm.lr_max_diff = -2: must be in [-1, 255]"},
        BadOption{"SgmThreads", [](MatcherOptions& o) { o.sgm.threads = -1; },
                  "matcher.sgm.threads = -1: must be in [0, 256]"},
        BadOption{"SgmMemory", [](MatcherOptions& o) { o.sgm.memory_mib = 2; },
                  "matcher.sgm.memory_mib = 2: must be in [4, 65536]"},
        BadOption{"SgmOverlap", [](MatcherOptions& o) { o.sgm.band_overlap_rows = 2000; },
                  "matcher.sgm.band_overlap_rows = 2000: must be in [0, 1024]"},
        BadOption{"BmBlockSizeSmall", [](MatcherOptions& o) { o.bm.block_size = 3; },
                  "matcher.bm.block_size = 3: must be in [5, 255]"},
        BadOption{"BmBlockSizeEven", [](MatcherOptions& o) { o.bm.block_size = 10; },
                  "matcher.bm.block_size = 10: must be odd"},
        BadOption{"BmPreFilterCap", [](MatcherOptions& o) { o.bm.pre_filter_cap = 64; },
                  "matcher.bm.pre_filter_cap = 64: must be in [1, 63]"},
        BadOption{"BmTextureThreshold", [](MatcherOptions& o) { o.bm.texture_threshold = -1; },
                  "matcher.bm.texture_threshold = -1: must be in [0, 100000]"},
        BadOption{"BmUniquenessRatio", [](MatcherOptions& o) { o.bm.uniqueness_ratio = 101; },
                  "matcher.bm.uniqueness_ratio = 101: must be in [0, 100]"},
        BadOption{"BmSpeckleWindow", [](MatcherOptions& o) { o.bm.speckle_window_size = -5; },
                  "matcher.bm.speckle_window_size = -5: must be in [0, 10000]"},
        BadOption{"BmSpeckleRange", [](MatcherOptions& o) { o.bm.speckle_range = 300; },
                  "matcher.bm.speckle_range = 300: must be in [0, 255]"},
        BadOption{"BmDisp12MaxDiff", [](MatcherOptions& o) { o.bm.disp12_max_diff = -2; },
                  "matcher.bm.disp12_max_diff = -2: must be in [-1, 255]"},
        BadOption{"SgbmBlockSizeLarge", [](MatcherOptions& o) { o.sgbm.block_size = 33; },
                  "matcher.sgbm.block_size = 33: must be in [1, 31]"},
        BadOption{"SgbmBlockSizeEven", [](MatcherOptions& o) { o.sgbm.block_size = 4; },
                  "matcher.sgbm.block_size = 4: must be odd"},
        BadOption{"SgbmP1Negative", [](MatcherOptions& o) { o.sgbm.p1 = -1; },
                  "matcher.sgbm.p1 = -1: must be in [0, 100000]"},
        BadOption{"SgbmP2Zero", [](MatcherOptions& o) { o.sgbm.p2 = 0; },
                  "matcher.sgbm.p2 = 0: must be in [1, 100000]"},
        BadOption{"SgbmP2NotAboveP1",
                  [](MatcherOptions& o) {
                    o.sgbm.p1 = 300;
                    o.sgbm.p2 = 300;
                  },
                  "matcher.sgbm.p2 = 300: must be greater than matcher.sgbm.p1 = 300"},
        BadOption{"SgbmPreFilterCap", [](MatcherOptions& o) { o.sgbm.pre_filter_cap = 0; },
                  "matcher.sgbm.pre_filter_cap = 0: must be in [1, 63]"},
        BadOption{"SgbmUniquenessRatio", [](MatcherOptions& o) { o.sgbm.uniqueness_ratio = -1; },
                  "matcher.sgbm.uniqueness_ratio = -1: must be in [0, 100]"},
        BadOption{"SgbmSpeckleWindow",
                  [](MatcherOptions& o) { o.sgbm.speckle_window_size = 10001; },
                  "matcher.sgbm.speckle_window_size = 10001: must be in [0, 10000]"},
        BadOption{"SgbmSpeckleRange", [](MatcherOptions& o) { o.sgbm.speckle_range = -1; },
                  "matcher.sgbm.speckle_range = -1: must be in [0, 255]"},
        BadOption{"SgbmDisp12MaxDiff", [](MatcherOptions& o) { o.sgbm.disp12_max_diff = 256; },
                  "matcher.sgbm.disp12_max_diff = 256: must be in [-1, 255]"}),
    [](const ::testing::TestParamInfo<BadOption>& p) { return p.param.name; });

// ---------------------------------------------------------------------------------------------
// compute(): input errors are Status, never a crash, for every matcher
// ---------------------------------------------------------------------------------------------

class ComputeRejects : public ::testing::TestWithParam<MatcherKind> {
 protected:
  std::unique_ptr<Matcher> make(int max_disparity = 16) {
    MatcherOptions o;
    o.kind = GetParam();
    o.max_disparity = max_disparity;
    auto m = create_matcher(o);
    EXPECT_TRUE(m.has_value()) << m.status().message();
    return std::move(m).value();
  }
};

TEST_P(ComputeRejects, SizesDiffer) {
  auto m = make();
  Gray l(64, 48, 10);
  Gray r(60, 48, 10);
  Disparity out(64, 48);
  const Status st = m->compute(l.view(), r.view(), out.view());
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), "left image is 64x48 but right image is 60x48: sizes must be equal");
}

TEST_P(ComputeRejects, OutputSizeDiffers) {
  auto m = make();
  Gray l(64, 48, 10);
  Disparity out(64, 40);
  const Status st = m->compute(l.view(), l.view(), out.view());
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(),
            "disparity output is 64x40 but the images are 64x48: sizes must be equal");
}

TEST_P(ComputeRejects, EmptyImages) {
  auto m = make();
  Gray l(64, 48, 10);
  Gray empty;
  Disparity out(64, 48);
  EXPECT_EQ(m->compute(empty.view(), l.view(), out.view()).message(), "left image is empty");
  EXPECT_EQ(m->compute(l.view(), empty.view(), out.view()).message(), "right image is empty");
}

TEST_P(ComputeRejects, MaxDisparityNotBelowWidth) {
  auto m = make(32);
  Gray l(32, 20, 10);
  Disparity out(32, 20);
  const Status st = m->compute(l.view(), l.view(), out.view());
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), "matcher.max_disparity = 32: must be below the image width 32");
}

TEST_P(ComputeRejects, ImageTooWide) {
  auto m = make();
  std::vector<std::uint8_t> pixels(70000, 0);
  GrayView wide(pixels.data(), 70000, 1);
  DisparityView out(pixels.data(), 70000, 1);
  const Status st = m->compute(wide, wide, out);
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), "image size 70000x1: width and height must be at most 65535");
}

INSTANTIATE_TEST_SUITE_P(AllMatchers, ComputeRejects,
                         ::testing::Values(MatcherKind::kBirchfieldTomasi, MatcherKind::kOpenCvBM,
                                           MatcherKind::kOpenCvSGBM, MatcherKind::kSemiGlobal),
                         [](const ::testing::TestParamInfo<MatcherKind>& p) {
                           switch (p.param) {
                             case MatcherKind::kBirchfieldTomasi:
                               return std::string("bt");
                             case MatcherKind::kOpenCvBM:
                               return std::string("opencv_bm");
                             case MatcherKind::kOpenCvSGBM:
                               return std::string("opencv_sgbm");
                             case MatcherKind::kSemiGlobal:
                               return std::string("sgm");
                             case MatcherKind::kGroundTruth:
                               break;
                           }
                           return std::string("unknown");
                         });

TEST(OpenCvBM, BlockLargerThanImageIsAnError) {
  MatcherOptions o;
  o.kind = MatcherKind::kOpenCvBM;
  o.max_disparity = 16;
  o.bm.block_size = 21;
  auto m = create_matcher(o);
  ASSERT_TRUE(m.has_value());
  Gray l(40, 15, 10);
  Disparity out(40, 15);
  const Status st = (*m)->compute(l.view(), l.view(), out.view());
  ASSERT_FALSE(st.is_ok());
  EXPECT_EQ(st.message(), "matcher.bm.block_size = 21: must not exceed the image size 40x15");
}

// ---------------------------------------------------------------------------------------------
// Names, presets, conversions
// ---------------------------------------------------------------------------------------------

TEST(MatcherKindNames, RoundTripAndUnknown) {
  EXPECT_TRUE(names_round_trip({MatcherKind::kBirchfieldTomasi, MatcherKind::kOpenCvBM,
                                MatcherKind::kOpenCvSGBM, MatcherKind::kSemiGlobal,
                                MatcherKind::kGroundTruth},
                               parse_matcher_kind));
  EXPECT_EQ(error_message(parse_matcher_kind("sad")),
            "matcher.kind = 'sad': must be one of sgm, bt, opencv-bm, opencv-sgbm, ground-truth");
}

TEST(MatcherPresets, BirchfieldKeepsDAndSetsOpenCvDefaults) {
  MatcherOptions base;
  base.kind = MatcherKind::kOpenCvSGBM;
  base.max_disparity = 48;
  base.bt.occlusion_penalty = 99;
  auto p = apply_matcher_preset("birchfield", base);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->kind, MatcherKind::kBirchfieldTomasi);
  EXPECT_EQ(p->max_disparity, 48);
  EXPECT_EQ(p->bt.occlusion_penalty, 25);
  EXPECT_EQ(p->bt.match_reward, 5);
  EXPECT_EQ(p->bt.resist_min_run, 12);
  EXPECT_EQ(p->bt.propagate_min_run, 15);
  EXPECT_EQ(p->bt.overrun_step_min_run, 25);
  // The birchfield preset is also the library's default.
  const BirchfieldTomasiOptions defaults;
  EXPECT_EQ(defaults.occlusion_penalty, p->bt.occlusion_penalty);
  EXPECT_EQ(defaults.match_reward, p->bt.match_reward);
  EXPECT_EQ(defaults.resist_min_run, p->bt.resist_min_run);
  EXPECT_EQ(defaults.propagate_min_run, p->bt.propagate_min_run);
  EXPECT_EQ(defaults.overrun_step_min_run, p->bt.overrun_step_min_run);
}

TEST(MatcherPresets, ThesisIsTheConstantSignature) {
  auto p = apply_matcher_preset("thesis");
  ASSERT_TRUE(p.has_value());
  // cvFindStereoCorrespondence(..., 20, 5, 12, 15, 25, 15), thesis Table 4.1.
  EXPECT_EQ(p->max_disparity, 20);
  EXPECT_EQ(p->bt.occlusion_penalty, 5);
  EXPECT_EQ(p->bt.match_reward, 12);
  EXPECT_EQ(p->bt.resist_min_run, 15);
  EXPECT_EQ(p->bt.propagate_min_run, 25);
  EXPECT_EQ(p->bt.overrun_step_min_run, 15);
  EXPECT_EQ(p->bt.dissimilarity, DissimilarityMode::kOneSided);
  EXPECT_TRUE(validate(*p).is_ok());
}

TEST(MatcherPresets, UnknownNameIsAnError) {
  EXPECT_EQ(error_message(apply_matcher_preset("middlebury")),
            "matcher preset 'middlebury': unknown; known presets are birchfield, thesis");
  EXPECT_EQ(matcher_preset_names(), (std::vector<std::string>{"birchfield", "thesis"}));
}

TEST(OpenCvNumDisparities, RoundsUpToSixteen) {
  EXPECT_EQ(opencv_num_disparities(1), 16);
  EXPECT_EQ(opencv_num_disparities(16), 16);
  EXPECT_EQ(opencv_num_disparities(20), 32);
  EXPECT_EQ(opencv_num_disparities(64), 64);
  EXPECT_EQ(opencv_num_disparities(255), 256);
}

TEST(ToGray8, ConvertsColourAndRejectsOtherDepths) {
  cv::Mat bgr(3, 4, CV_8UC3, cv::Scalar(0, 0, 255));
  auto g = to_gray8(bgr, "left.png");
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->type(), CV_8UC1);
  EXPECT_EQ(g->at<std::uint8_t>(0, 0), 76);  // 0.299 · 255, rounded
  cv::Mat bgra(3, 4, CV_8UC4, cv::Scalar(255, 0, 0, 255));
  ASSERT_TRUE(to_gray8(bgra, "x").has_value());
  cv::Mat gray(3, 4, CV_8UC1, cv::Scalar(9));
  auto same = to_gray8(gray, "x");
  ASSERT_TRUE(same.has_value());
  EXPECT_EQ(same->data, gray.data);  // passed through, not copied
  EXPECT_EQ(to_gray8(cv::Mat(3, 4, CV_16UC1), "deep.png").status().message(),
            "deep.png: 16-bit image: must be 8-bit");
  EXPECT_EQ(to_gray8(cv::Mat(3, 4, CV_8UC2), "two.png").status().message(),
            "two.png: 2 channels: must be 1, 3 or 4");
  EXPECT_EQ(to_gray8(cv::Mat(), "none.png").status().message(), "none.png: image is empty");
}

// ---------------------------------------------------------------------------------------------
// The OpenCV matchers behind the interface
// ---------------------------------------------------------------------------------------------

// A textured fronto-parallel plane at `shift` pixels: R(k) = L(k + shift).
void plane_pair(int w, int h, int shift, Gray& left, Gray& right) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> v(0, 255);
  Gray wide(w + shift, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w + shift; ++x) wide(x, y) = static_cast<std::uint8_t>(v(rng));
  }
  // Blur a little so that block matching sees a smooth texture.
  cv::Mat m = as_mat(wide);
  cv::GaussianBlur(m, m, cv::Size(3, 3), 0.8);
  left = Gray(w, h);
  right = Gray(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      left(x, y) = wide(x, y);
      right(x, y) = wide(x + shift, y);
    }
  }
}

double share_equal(const Disparity& d, int value, int x0) {
  long n = 0;
  long hit = 0;
  for (int y = 10; y < d.height() - 10; ++y) {
    for (int x = x0; x < d.width() - 10; ++x) {
      ++n;
      hit += d(x, y) == value ? 1 : 0;
    }
  }
  return static_cast<double>(hit) / static_cast<double>(n);
}

TEST(OpenCvMatchers, RecoverAPlaneAsIntegerLevels) {
  Gray l;
  Gray r;
  plane_pair(160, 80, 7, l, r);
  for (auto kind : {MatcherKind::kOpenCvBM, MatcherKind::kOpenCvSGBM,
                    MatcherKind::kBirchfieldTomasi, MatcherKind::kSemiGlobal}) {
    MatcherOptions o;
    o.kind = kind;
    o.max_disparity = 20;
    auto m = create_matcher(o);
    ASSERT_TRUE(m.has_value());
    Disparity out(160, 80);
    ASSERT_TRUE((*m)->compute(l.view(), r.view(), out.view()).is_ok());
    // OpenCV leaves numDisparities + block/2 columns at the left without estimates.
    EXPECT_GE(share_equal(out, 7, 40), 0.95) << to_string(kind);
  }
}

TEST(OpenCvMatchers, LevelsAboveMaxDisparityAreDropped) {
  Gray l;
  Gray r;
  plane_pair(160, 80, 25, l, r);
  MatcherOptions o;
  o.kind = MatcherKind::kOpenCvSGBM;
  o.max_disparity = 20;  // OpenCV searches 32 levels and finds 25
  auto m = create_matcher(o);
  ASSERT_TRUE(m.has_value());
  Disparity out(160, 80);
  ASSERT_TRUE((*m)->compute(l.view(), r.view(), out.view()).is_ok());
  EXPECT_EQ(share_equal(out, 25, 50), 0.0);
  EXPECT_GE(share_equal(out, 0, 50), 0.95);
  o.max_disparity = 30;
  auto wider = create_matcher(o);
  ASSERT_TRUE((*wider)->compute(l.view(), r.view(), out.view()).is_ok());
  EXPECT_GE(share_equal(out, 25, 50), 0.95);
}

TEST(Matchers, ReuseAcrossImageSizes) {
  Gray l1, r1, l2, r2;
  plane_pair(160, 80, 7, l1, r1);
  plane_pair(121, 37, 5, l2, r2);
  for (auto kind : {MatcherKind::kBirchfieldTomasi, MatcherKind::kOpenCvBM,
                    MatcherKind::kOpenCvSGBM, MatcherKind::kSemiGlobal}) {
    MatcherOptions o;
    o.kind = kind;
    o.max_disparity = 16;
    auto m = create_matcher(o);
    ASSERT_TRUE(m.has_value());
    Disparity a(160, 80), b(121, 37), c(160, 80);
    ASSERT_TRUE((*m)->compute(l1.view(), r1.view(), a.view()).is_ok());
    ASSERT_TRUE((*m)->compute(l2.view(), r2.view(), b.view()).is_ok());
    ASSERT_TRUE((*m)->compute(l1.view(), r1.view(), c.view()).is_ok());
    EXPECT_EQ(a, c) << to_string(kind);
  }
}

TEST(Matchers, SubpixelOutputRoundsToTheLevels) {
  // compute_subpixel gives disparity × 16; rounded, it is what compute() gives (bt: exactly
  // 16 × its levels; the others keep fractions).
  Gray l, r;
  plane_pair(160, 80, 7, l, r);
  for (auto kind : {MatcherKind::kBirchfieldTomasi, MatcherKind::kOpenCvBM,
                    MatcherKind::kOpenCvSGBM, MatcherKind::kSemiGlobal}) {
    MatcherOptions o;
    o.kind = kind;
    o.max_disparity = 20;
    auto m = create_matcher(o);
    ASSERT_TRUE(m.has_value());
    Disparity levels(160, 80);
    Image<std::uint16_t> sixteenths(160, 80);
    ASSERT_TRUE((*m)->compute(l.view(), r.view(), levels.view()).is_ok());
    ASSERT_TRUE((*m)->compute_subpixel(l.view(), r.view(), sixteenths.view()).is_ok());
    long estimated = 0;
    for (int y = 0; y < 80; ++y) {
      for (int x = 0; x < 160; ++x) {
        const int v = sixteenths(x, y);
        if (kind == MatcherKind::kBirchfieldTomasi) {
          ASSERT_EQ(v, 16 * levels(x, y)) << x << ", " << y;
        } else if (v == 0) {
          ASSERT_EQ(levels(x, y), 0) << to_string(kind) << " " << x << ", " << y;
        } else {
          ASSERT_EQ(levels(x, y), std::clamp((v + 8) / 16, 1, 20))
              << to_string(kind) << " " << x << ", " << y;
          ++estimated;
        }
      }
    }
    if (kind != MatcherKind::kBirchfieldTomasi) {
      EXPECT_GT(estimated, 5000) << to_string(kind);
    }
  }
}

TEST(Matchers, StridedViewsAreRead) {
  // A view into a wider buffer (stride > width) must give the same result as a packed copy.
  Gray l, r;
  plane_pair(100, 30, 4, l, r);
  Gray lw(130, 30, 0), rw(130, 30, 0);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 100; ++x) {
      lw(x + 7, y) = l(x, y);
      rw(x + 7, y) = r(x, y);
    }
  }
  GrayView lv(lw.data() + 7, 100, 30, 130);
  GrayView rv(rw.data() + 7, 100, 30, 130);
  MatcherOptions o;
  o.max_disparity = 12;
  auto m = create_matcher(o);
  ASSERT_TRUE(m.has_value());
  Disparity packed(100, 30), strided(100, 30);
  ASSERT_TRUE((*m)->compute(l.view(), r.view(), packed.view()).is_ok());
  ASSERT_TRUE((*m)->compute(lv, rv, strided.view()).is_ok());
  EXPECT_EQ(packed, strided);
}

}  // namespace
}  // namespace stereomap::stereo

namespace stereomap::stereo {
namespace {

TEST(GroundTruth, SixteenthsAreRoundedAndKeptToTheSearchRange) {
  cv::Mat gt(1, 7, CV_32F);
  const float v[] = {0.0f, 10.03f, 10.04f, 47.99f, 48.5f, std::nanf(""), 0.01f};
  for (int i = 0; i < 7; ++i) gt.at<float>(0, i) = v[i];
  Image<std::uint16_t> out(7, 1);
  ASSERT_TRUE(ground_truth_sixteenths(gt, 48, out.view()).is_ok());
  const std::uint16_t want[] = {0, 160, 161, 768, 0, 0, 1};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(out(i, 0), want[i]) << i;
  Image<std::uint16_t> small(6, 1);
  EXPECT_EQ(ground_truth_sixteenths(gt, 48, small.view()).message(),
            "ground-truth disparity is 7x1, the images 6x1");
  cv::Mat wrong(1, 7, CV_16U);
  EXPECT_FALSE(ground_truth_sixteenths(wrong, 48, out.view()).is_ok());
  MatcherOptions gt_options;
  gt_options.kind = MatcherKind::kGroundTruth;
  auto m = create_matcher(gt_options);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(parse_matcher_kind("ground-truth").value(), MatcherKind::kGroundTruth);
}

}  // namespace
}  // namespace stereomap::stereo
