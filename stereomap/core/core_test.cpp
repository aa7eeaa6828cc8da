#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include "stereomap/core/cv_interop.h"
#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/core/geometry.h"
#include "stereomap/core/histogram.h"
#include "stereomap/core/image.h"
#include "stereomap/core/progress.h"
#include "stereomap/core/range.h"
#include "stereomap/core/status.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;

TEST(Image, ViewRowsFollowStride) {
  std::vector<int> buf(4 * 3);
  for (int i = 0; i < 12; ++i) buf[i] = i;
  ImageView<int> v(buf.data(), 3, 3, 4);  // 3 wide, padded to 4
  EXPECT_EQ(v(0, 1), 4);
  EXPECT_EQ(v(2, 2), 10);
  EXPECT_TRUE(v.contains(2, 2));
  EXPECT_FALSE(v.contains(3, 0));
}

TEST(Image, CopyOfIsDeepAndEqual) {
  Image<std::uint8_t> a(5, 4, 7);
  a(3, 2) = 9;
  auto b = Image<std::uint8_t>::copy_of(a.view());
  EXPECT_EQ(a, b);
  b(0, 0) = 1;
  EXPECT_NE(a, b);
}

TEST(Image, MatInteropSharesPixels) {
  cv::Mat m(3, 5, CV_8UC1, cv::Scalar(0));
  auto v = as_view<std::uint8_t>(m);
  v(4, 2) = 42;
  EXPECT_EQ(m.at<std::uint8_t>(2, 4), 42);
  cv::Mat roi = m(cv::Rect(1, 1, 3, 2));
  auto rv = as_view<std::uint8_t>(roi);
  EXPECT_EQ(rv.stride(), 5);
  Image<std::uint8_t> img(4, 2, 3);
  cv::Mat back = as_mat(img);
  back.at<std::uint8_t>(1, 3) = 8;
  EXPECT_EQ(img(3, 1), 8);
}

TEST(Status, CarriesMessageAndContext) {
  Status ok = Status::ok();
  EXPECT_TRUE(ok.is_ok());
  Status err = Status::error("must be in [1, 255]").with_context("matcher.max_disparity = 0");
  EXPECT_FALSE(err);
  EXPECT_EQ(err.message(), "matcher.max_disparity = 0: must be in [1, 255]");
  Expected<int> e = Status::error("bad");
  EXPECT_FALSE(e.has_value());
  EXPECT_EQ(e.status().message(), "bad");
  Expected<int> v = 3;
  EXPECT_EQ(*v, 3);
  EXPECT_TRUE(v.status().is_ok());
}

TEST(Pose2D, IdentityComposeAndInverse) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-5000, 5000), ang(-4, 4);
  const Pose2D id;
  for (int i = 0; i < 100; ++i) {
    Pose2D p{pos(rng), pos(rng), ang(rng)};
    Pose2D q{pos(rng), pos(rng), ang(rng)};
    Pose2D pi = p.compose(p.inverse());
    EXPECT_NEAR(pi.x_mm, 0, 1e-9);
    EXPECT_NEAR(pi.y_mm, 0, 1e-9);
    EXPECT_NEAR(pi.theta_rad, 0, 1e-12);
    Pose2D pid = p.compose(id);
    EXPECT_NEAR(pid.x_mm, p.x_mm, 1e-9);
    // (p∘q)(x) == p(q(x))
    Point2 x{pos(rng), pos(rng)};
    Point2 a = p.compose(q).apply(x), b = p.apply(q.apply(x));
    EXPECT_NEAR(a.x, b.x, 1e-8);
    EXPECT_NEAR(a.y, b.y, 1e-8);
  }
  // Tiny angles stay tiny and wrap keeps angles in (-pi, pi].
  EXPECT_NEAR(wrap_angle(1e-12), 1e-12, 1e-18);
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
}

TEST(Pose2D, QuarterTurnMovesForwardToLeft) {
  Pose2D p{1000, 0, deg_to_rad(90)};
  Point2 w = p.apply({500, 0});
  EXPECT_NEAR(w.x, 1000, 1e-9);
  EXPECT_NEAR(w.y, 500, 1e-9);
}

TEST(StereoRig, DepthAndDisparityAreInverse) {
  StereoRig rig{{400, 400, 160, 120, 320, 240}, 90};
  EXPECT_DOUBLE_EQ(rig.disparity_px(3600), 10.0);
  EXPECT_DOUBLE_EQ(rig.depth_mm(10.0), 3600.0);
  EXPECT_TRUE(std::isinf(rig.depth_mm(0)));
}

TEST(Files, AtomicWriteReplacesWholeFileAndLeavesNoTemp) {
  fs::path dir = fs::temp_directory_path() / "stereomap_core_test";
  fs::create_directories(dir);
  fs::path f = dir / "a.txt";
  ASSERT_TRUE(write_file_atomically(f, "first").is_ok());
  ASSERT_TRUE(write_file_atomically(f, "second").is_ok());
  EXPECT_EQ(*read_file(f), "second");
  // A writer that fails leaves the old content.
  Status st = write_file_atomically(f, [](std::ostream& out) {
    out << "partial";
    return Status::error("generator failed");
  });
  EXPECT_FALSE(st);
  EXPECT_EQ(*read_file(f), "second");
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_FALSE(read_file(dir / "missing.txt").has_value());
  EXPECT_NE(read_file(dir / "missing.txt").status().message().find("missing.txt"),
            std::string::npos);
  EXPECT_FALSE(write_file_atomically(dir / "no" / "such" / "dir.txt", "x"));
  fs::remove_all(dir);
}

TEST(Files, AtomicWriteWithoutSyncStillReplacesWholeFileAndLeavesNoTemp) {
  fs::path dir = fs::temp_directory_path() / "stereomap_core_test_crash";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::path f = dir / "t.jpg";
  ASSERT_TRUE(write_file_atomically(f, "first", Durability::kCrash));
  ASSERT_TRUE(write_file_atomically(f, "second", Durability::kCrash));
  EXPECT_EQ(*read_file(f), "second");
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  EXPECT_EQ(write_file_atomically(dir / "no" / "t.jpg", "x", Durability::kCrash).message().rfind(
                (dir / "no" / "t.jpg").string() + ": cannot open for writing", 0),
            0u);
  fs::remove_all(dir);
}

// A rename that failed said "cannot rename temporary file: Success": the removal of the
// temporary file had overwritten the rename's error.
TEST(Files, AFailedRenameSaysWhyAndLeavesNoTemp) {
  fs::path dir = fs::temp_directory_path() / "stereomap_core_test_rename";
  fs::remove_all(dir);
  fs::create_directories(dir / "taken" / "x");  // a non-empty folder where the file goes
  for (const Durability d : {Durability::kPowerCut, Durability::kCrash}) {
    const Status st = write_file_atomically(dir / "taken", "bytes", d);
    EXPECT_EQ(st.message(), (dir / "taken").string() +
                                ": cannot rename temporary file: " + std::strerror(EISDIR));
  }
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 0);
  fs::remove_all(dir);
}

// Issue 16: settings files (configuration, scene, calibration) are refused past a size, before
// they are read whole into a parser.
TEST(Files, ReadFileWithALimitRefusesLargerFilesBeforeReading) {
  fs::path dir = fs::temp_directory_path() / "stereomap_core_test_limit";
  fs::create_directories(dir);
  const fs::path f = dir / "c.yaml";
  ASSERT_TRUE(write_file_atomically(f, "0123456789"));
  EXPECT_EQ(*read_file(f, 10, "a configuration"), "0123456789");
  auto big = read_file(f, 9, "a configuration");
  ASSERT_FALSE(big);
  EXPECT_EQ(big.status().message(),
            f.string() + ": 10 bytes, more than the 9 bytes a configuration may have");
  auto missing = read_file(dir / "none.yaml", 9, "a configuration");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.status().message().find("none.yaml: cannot open"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Progress, FormatsRateAndEta) {
  EXPECT_EQ(Progress::format("frames", 50, 100, 5.0, ""),
            "frames 50/100 ( 50%) 10.0 fps ETA 5s");
  EXPECT_EQ(Progress::format("frames", 7, 0, 1.0, "3 objects"), "frames 7 7.0 fps  3 objects");
  // Issue 20: the first update, 0.16 µs after the start, showed 6 250 000 fps.
  EXPECT_EQ(Progress::format("frames", 1, 100, 0.00000016, ""), "frames 1/100 (  1%) -- fps ETA --");
  EXPECT_EQ(Progress::format("frames", 1, 0, 0.4, ""), "frames 1 -- fps");
  EXPECT_EQ(Progress::format("frames", 0, 100, 2.0, ""), "frames 0/100 (  0%) -- fps ETA --");
}

TEST(Progress, SilentWhenDisabled) {
  std::FILE* f = std::tmpfile();
  {
    Progress p("x", 10, f, false);
    for (int i = 0; i <= 10; ++i) p.update(i);
  }
  EXPECT_EQ(std::ftell(f), 0);
  std::fclose(f);
}

// A quoted field keeps an error on one line: control bytes escaped, long fields cut.
// Nearest rank on the sorted samples: the value a vector of every sample would give.
double exact_percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  return v[static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size()))) - 1];
}

TEST(LogHistogram, PercentilesWithinHalfABinOfTheExactNearestRank) {
  std::mt19937 rng(7);
  std::lognormal_distribution<double> frame_ms(std::log(12.0), 0.6);  // a frame time's spread
  LogHistogram h;
  std::vector<double> all;
  double sum = 0;
  for (int i = 0; i < 100000; ++i) {
    const double v = frame_ms(rng);
    h.add(v);
    all.push_back(v);
    sum += v;
  }
  EXPECT_EQ(h.count(), 100000);
  EXPECT_NEAR(h.mean(), sum / 100000, 1e-9);
  for (double p : {1.0, 50.0, 90.0, 99.0, 99.9}) {
    const double exact = exact_percentile(all, p);
    EXPECT_NEAR(h.percentile(p), exact, 0.005 * exact) << "p" << p;
  }
  EXPECT_DOUBLE_EQ(h.percentile(0), *std::min_element(all.begin(), all.end()));
  EXPECT_DOUBLE_EQ(h.percentile(100), *std::max_element(all.begin(), all.end()));
}

TEST(LogHistogram, FewValuesAndTheEdgesAreExact) {
  LogHistogram h;
  EXPECT_DOUBLE_EQ(h.percentile(50), 0.0);
  EXPECT_DOUBLE_EQ(h.mean(), 0.0);
  h.add(3.25);
  EXPECT_DOUBLE_EQ(h.percentile(50), 3.25);
  EXPECT_DOUBLE_EQ(h.percentile(99), 3.25);
  h.add(0.0);     // below the lowest bin: counted there
  h.add(5e9);     // above the highest: counted in the last
  h.add(NAN);     // not a duration: ignored
  EXPECT_EQ(h.count(), 3);
  EXPECT_DOUBLE_EQ(h.percentile(1), 0.0);
  EXPECT_DOUBLE_EQ(h.percentile(100), 5e9);
  EXPECT_NEAR(h.percentile(50), 3.25, 0.005 * 3.25);
}

TEST(FieldText, EscapesControlBytesAndCutsLongFields) {
  EXPECT_EQ(field_text("1.5e3"), "1.5e3");
  EXPECT_EQ(field_text(std::string("a\r\nb\t\0\x7f", 7)), "a\\r\\nb\\t\\x00\\x7f");
  EXPECT_EQ(field_text(std::string(70, 'x')), std::string(64, 'x') + "...");
  EXPECT_EQ(field_text("\xc3\xa9"), "\xc3\xa9");  // UTF-8 passes through
}

TEST(Range, ContainsItsClosedEndsOnlyAndSaysWhatItIs) {
  const Range r = open_closed(0, 1e6);
  EXPECT_FALSE(r.contains(0));
  EXPECT_TRUE(r.contains(1e-300));
  EXPECT_TRUE(r.contains(1e6));
  EXPECT_FALSE(r.contains(std::nextafter(1e6, 2e6)));
  EXPECT_FALSE(r.contains(std::nan("")));
  EXPECT_EQ(r.text(), "(0, 1e6]");
  EXPECT_EQ(closed(-1, 100000).text(), "[-1, 100000]");
  EXPECT_EQ(open(0.5, 1).text(), "(0.5, 1)");
  EXPECT_EQ(closed(0.0625, 4).text(), "[0.0625, 4]");
  EXPECT_EQ(at_least(0).text(), ">= 0");
  EXPECT_EQ(above(0).text(), "> 0");
  EXPECT_EQ(Range{}.text(), "");
  EXPECT_FALSE(Range{}.bounded());
  EXPECT_TRUE(Range{}.contains(-1e300));
  EXPECT_EQ(check_in("matcher.sgm.p1", 300, closed(1, 255)).message(),
            "matcher.sgm.p1 = 300: must be in [1, 255]");
  EXPECT_EQ(check_in("camera.fx", -0.5, above(0)).message(), "camera.fx = -0.5: must be > 0");
  EXPECT_TRUE(check_in("camera.fx", 0.5, above(0)));
}

}  // namespace
}  // namespace stereomap
