// read_calibration() on the other formats it accepts: ROS camera_info pairs and OpenCV stereo
// FileStorage files; write_camera_info_pair() round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <opencv2/calib3d.hpp>

#include "stereomap/io/calib.h"
#include "stereomap/io/camera_info.h"
#include "stereomap/io/test_data.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class CalibFormats : public testing::TempDirTest {
 protected:
  CalibFormats() : TempDirTest("calib_formats_") {}

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
  }
  // The one-line error of reading `name`; fails the test when it reads.
  std::string error_of(const std::string& name) const {
    auto r = read_calibration(dir_ / name);
    EXPECT_FALSE(r.has_value()) << name << " read";
    return r.has_value() ? std::string() : r.status().message();
  }
};

// One camera_info file as ROS camera_calibration writes it; `p` is the 12 numbers of P.
std::string camera_info(const std::string& name, int width, const std::string& k,
                        const std::string& d, const std::string& r, const std::string& p) {
  return "image_width: " + std::to_string(width) +
         "\nimage_height: 480\ncamera_name: " + name +
         "\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [" + k +
         "]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
         "  data: [" + d + "]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [" + r +
         "]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [" + p + "]\n";
}

// A raw pair by hand: rectified fx 700 px, cx 310, cy 235, baseline 0.5 m (ROS: metres), so the
// right P[0][3] = -700 · 0.5 = -350. R1 and R2 turn by 0.01 rad about y.
constexpr const char* kLeftK = "710, 0, 320, 0, 712, 240, 0, 0, 1";
constexpr const char* kRightK = "705, 0, 318, 0, 706, 242, 0, 0, 1";
constexpr const char* kDist = "-0.2, 0.05, 0.001, -0.002, 0";
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string rotation_about_y(double rad) {
  return num(std::cos(rad)) + ", 0, " + num(std::sin(rad)) + ", 0, 1, 0, " +
         num(-std::sin(rad)) + ", 0, " + num(std::cos(rad));
}
const std::string kR1 = rotation_about_y(0.01);
const std::string kR2 = rotation_about_y(-0.01);
constexpr const char* kLeftP = "700, 0, 310, 0, 0, 700, 235, 0, 0, 0, 1, 0";
constexpr const char* kRightP = "700, 0, 310, -350, 0, 700, 235, 0, 0, 0, 1, 0";
constexpr const char* kEye = "1, 0, 0, 0, 1, 0, 0, 0, 1";
constexpr const char* kZero = "0, 0, 0, 0, 0";

TEST_F(CalibFormats, HandWrittenRawCameraInfoPairIsThatRig) {
  write("left.yaml", camera_info("stereo/left", 640, kLeftK, kDist, kR1, kLeftP));
  write("right.yaml", camera_info("stereo/right", 640, kRightK, kDist, kR2, kRightP));
  auto c = read_calibration(dir_ / "left.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  EXPECT_FALSE(c->rectified);
  EXPECT_EQ(c->image_width, 640);
  EXPECT_EQ(c->image_height, 480);
  const StereoRig rig = c->rig();
  EXPECT_DOUBLE_EQ(rig.intrinsics.fx, 700);
  EXPECT_DOUBLE_EQ(rig.intrinsics.cx, 310);
  EXPECT_DOUBLE_EQ(rig.intrinsics.cy, 235);
  EXPECT_DOUBLE_EQ(rig.baseline_mm, 500);
  // The raw models land where the rectifier looks for them, P's baseline term in mm.
  EXPECT_DOUBLE_EQ(c->K1.at<double>(0, 0), 710);
  EXPECT_DOUBLE_EQ(c->K2.at<double>(1, 2), 242);
  EXPECT_DOUBLE_EQ(c->D1.at<double>(0, 0), -0.2);
  EXPECT_EQ(c->D2.cols, 5);
  EXPECT_NEAR(c->R1.at<double>(0, 2), std::sin(0.01), 1e-6);
  EXPECT_NEAR(c->R2.at<double>(0, 2), -std::sin(0.01), 1e-6);
  EXPECT_DOUBLE_EQ(c->P2.at<double>(0, 3), -350000);
  // R, T between the raw cameras: R2ᵀR1 turns by 0.02 rad, T = R2ᵀ(-500, 0, 0).
  EXPECT_NEAR(c->R.at<double>(0, 2), std::sin(0.02), 1e-6);
  EXPECT_NEAR(c->T.at<double>(0), -500 * std::cos(0.01), 1e-3);
  EXPECT_NEAR(c->T.at<double>(2), 500 * std::sin(0.01), 1e-3);
  EXPECT_NEAR(cv::norm(c->T), 500, 1e-9);
}

TEST_F(CalibFormats, CameraInfoPairNeedingNoRemapIsRectified) {
  const char* k = "700, 0, 310, 0, 700, 235, 0, 0, 1";
  write("cam_left.yaml", camera_info("left", 640, k, kZero, kEye, kLeftP));
  write("cam_right.yaml", camera_info("right", 640, k, kZero, kEye, kRightP));
  auto c = read_calibration(dir_ / "cam_left.yaml");
  ASSERT_TRUE(c.has_value()) << c.status().message();
  EXPECT_TRUE(c->rectified);
  EXPECT_TRUE(c->K1.empty());
  EXPECT_DOUBLE_EQ(c->rig().intrinsics.fx, 700);
  EXPECT_DOUBLE_EQ(c->rig().baseline_mm, 500);
  // K differing from P's camera matrix (a scaled rectification) still needs the remap.
  write("cam_left.yaml",
        camera_info("left", 640, "800, 0, 320, 0, 800, 240, 0, 0, 1", kZero, kEye, kLeftP));
  auto raw = read_calibration(dir_ / "cam_left.yaml");
  ASSERT_TRUE(raw.has_value()) << raw.status().message();
  EXPECT_FALSE(raw->rectified);
}

TEST_F(CalibFormats, PairRuleReplacesTheLastLeftInTheFileName) {
  EXPECT_EQ(*camera_info_partner("/a/left.yaml"), fs::path("/a/right.yaml"));
  EXPECT_EQ(*camera_info_partner("/left/cam_Left_info.yaml"), fs::path("/left/cam_Right_info.yaml"));
  EXPECT_EQ(*camera_info_partner("LEFT.yml"), fs::path("RIGHT.yml"));
  EXPECT_EQ(*camera_info_partner("left_rig_left.yaml"), fs::path("left_rig_right.yaml"));
  // Given the right camera's file, or a name without "left": the rule, in one line.
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2, kRightP));
  EXPECT_EQ(error_of("right.yaml"),
            path("right.yaml") +
                ": a ROS camera_info file whose name has no 'left': give the left camera's file, "
                "named with 'left' (left.yaml, cam_left.yaml); the right one is the same name "
                "with 'right' for 'left', in the same folder");
  write("left.yaml", camera_info("left", 640, kLeftK, kDist, kR1, kLeftP));
  fs::remove(dir_ / "right.yaml");
  EXPECT_EQ(error_of("left.yaml"),
            path("right.yaml") + ": no such file (the right camera's file for " +
                path("left.yaml") + ": the same name with 'right' for 'left')");
}

TEST_F(CalibFormats, InconsistentCameraInfoPairsNameTheField) {
  write("left.yaml", camera_info("left", 640, kLeftK, kDist, kR1, kLeftP));
  write("right.yaml", camera_info("right", 320, kRightK, kDist, kR2, kRightP));
  EXPECT_EQ(error_of("left.yaml"),
            path("left.yaml") + ", " + path("right.yaml") +
                ": image_width/image_height differ (640x480 and 320x480): both cameras must "
                "have the same image size");
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2, kLeftP));
  EXPECT_EQ(error_of("left.yaml"),
            path("right.yaml") +
                ": projection_matrix[0][3] = 0: no baseline; the right camera's P must hold "
                "-fx·B (is this a monocular calibration?)");
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2,
                                  "700, 0, 310, 350, 0, 700, 235, 0, 0, 0, 1, 0"));
  EXPECT_EQ(error_of("left.yaml"),
            path("right.yaml") +
                ": projection_matrix[0][3] = 350: the baseline comes out negative (-500 mm); "
                "are left and right swapped?");
  // The files themselves swapped: the left one has the baseline term.
  write("left.yaml", camera_info("left", 640, kLeftK, kDist, kR1, kRightP));
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2, kLeftP));
  EXPECT_EQ(error_of("left.yaml"),
            path("left.yaml") +
                ": projection_matrix[0][3] = -350: must be 0 for the left camera; are left and "
                "right swapped?");
  write("left.yaml", camera_info("left", 640, kLeftK, kDist, kR1, kLeftP));
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2,
                                  "700, 0, 330, -350, 0, 700, 235, 0, 0, 0, 1, 0"));
  EXPECT_EQ(error_of("left.yaml"),
            path("right.yaml") + ": projection_matrix[0][2] = 330 differs from " +
                path("left.yaml") +
                "'s 310: both must share one camera matrix (zero disparity at infinity)");
}

// `text` with its only `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST_F(CalibFormats, BadCameraInfoFieldsNameFileAndKey) {
  write("right.yaml", camera_info("right", 640, kRightK, kDist, kR2, kRightP));
  const auto left_error = [&](const std::string& text) {
    write("left.yaml", text);
    return error_of("left.yaml");
  };
  const std::string good = camera_info("left", 640, kLeftK, kDist, kR1, kLeftP);
  EXPECT_EQ(left_error(replaced(good, "-0.002, 0]", "-0.002]")), path("left.yaml") +
                               ": distortion_coefficients.data: must have rows·cols = 5 numbers, "
                               "has 4");
  EXPECT_EQ(left_error(replaced(good, "plumb_bob", "equidistant")), path("left.yaml") +
                               ": distortion_model = 'equidistant': not supported; stereomap "
                               "rectifies plumb_bob and rational_polynomial (OpenCV's pinhole "
                               "model)");
  EXPECT_EQ(left_error(camera_info("left", 640, kLeftK, kDist, "1, 0, 0, 0, 1, 0, 0, 0, 2",
                                   kLeftP)),
            path("left.yaml") + ": rectification_matrix: not a rotation matrix");
  EXPECT_EQ(left_error(replaced(good, "rows: 3\n  cols: 4", "rows: 3\n  cols: 3")), path("left.yaml") + ": projection_matrix: must be 3x4, is 3x3");
}

using testing::raw_calibration;

void expect_same_mat(const cv::Mat& a, const cv::Mat& b, const char* name) {
  ASSERT_EQ(a.size(), b.size()) << name;
  EXPECT_LE(cv::norm(a - b, cv::NORM_INF), 1e-9 * std::max(1.0, cv::norm(b, cv::NORM_INF)))
      << name << "\n" << a << "\n" << b;
}

TEST_F(CalibFormats, WrittenCameraInfoPairReadsBackToTheSameRig) {
  const stereo::Calibration c = raw_calibration();
  ASSERT_TRUE(write_camera_info_pair(dir_ / "ros", c).is_ok());
  auto back = read_calibration(dir_ / "ros" / "left.yaml");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_FALSE(back->rectified);
  // Up to the text's last digit (P's baseline column goes through metres).
  EXPECT_NEAR(back->rig().intrinsics.fx, c.rig().intrinsics.fx, 1e-7);
  EXPECT_NEAR(back->rig().intrinsics.cx, c.rig().intrinsics.cx, 1e-7);
  EXPECT_NEAR(back->rig().baseline_mm, c.rig().baseline_mm, 1e-7);
  expect_same_mat(back->K1, c.K1, "K1");
  expect_same_mat(back->K2, c.K2, "K2");
  expect_same_mat(back->D1, c.D1, "D1");
  // brown4's 4 coefficients become plumb_bob's 5 with k3 = 0, which OpenCV reads the same.
  ASSERT_EQ(back->D2.cols, 5);
  EXPECT_DOUBLE_EQ(back->D2.at<double>(0, 3), 0.002);
  EXPECT_DOUBLE_EQ(back->D2.at<double>(0, 4), 0.0);
  expect_same_mat(back->R1, c.R1, "R1");
  expect_same_mat(back->R2, c.R2, "R2");
  expect_same_mat(back->P1, c.P1, "P1");
  expect_same_mat(back->P2, c.P2, "P2");
  // R and T are derived from R1, R2 and the baseline: the same rig up to the file's digits.
  EXPECT_LE(cv::norm(back->R - c.R, cv::NORM_INF), 1e-9);
  EXPECT_LE(cv::norm(back->T - c.T, cv::NORM_INF), 1e-6);
  // What ROS reads: metres in P.
  const std::string right = slurp(dir_ / "ros" / "right.yaml");
  EXPECT_NE(right.find("distortion_model: plumb_bob"), std::string::npos) << right;
  EXPECT_NE(right.find(std::to_string(-c.P2.at<double>(0, 0) * c.baseline_mm / 1000).substr(0, 7)),
            std::string::npos)
      << right;
}

TEST_F(CalibFormats, WrittenRectifiedCameraInfoPairReadsBackRectified) {
  const stereo::Calibration c = testing::rectified_calibration(320, 240, 250.0, 251.0, 90.0);
  ASSERT_TRUE(write_camera_info_pair(dir_, c).is_ok());
  auto back = read_calibration(dir_ / "left.yaml");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_TRUE(back->rectified);
  EXPECT_DOUBLE_EQ(back->rig().intrinsics.fx, 250.0);
  EXPECT_DOUBLE_EQ(back->rig().intrinsics.fy, 251.0);
  EXPECT_DOUBLE_EQ(back->rig().intrinsics.cy, 119.5);
  EXPECT_NEAR(back->rig().baseline_mm, 90.0, 1e-9);
  EXPECT_EQ(back->rig().intrinsics.width, 320);
}

TEST_F(CalibFormats, CameraInfoWriterRejectsADistortionRosCannotHold) {
  stereo::Calibration c = raw_calibration();
  c.D1 = cv::Mat::zeros(1, 14, CV_64F);
  const Status st = write_camera_info_pair(dir_ / "ros", c);
  EXPECT_EQ(st.message(), (dir_ / "ros").string() +
                              ": D1: has 14 coefficients; ROS camera_info has no model for them "
                              "(plumb_bob 5, rational_polynomial 8)");
  EXPECT_FALSE(fs::exists(dir_ / "ros" / "left.yaml"));
}

// An OpenCV stereo calibration as a script saves it with cv::FileStorage.
void write_opencv(const fs::path& file, const stereo::Calibration& c, bool with_rectification,
                  double t_scale = 1.0, const char* t_unit = nullptr) {
  cv::FileStorage out(file.string(), cv::FileStorage::WRITE);
  out << "imageSize" << cv::Size(c.image_width, c.image_height);
  out << "M1" << c.K1 << "D1" << c.D1 << "M2" << c.K2 << "D2" << c.D2;
  out << "R" << c.R << "T" << cv::Mat(c.T * t_scale);
  if (t_unit) out << "T_unit" << t_unit;
  if (with_rectification) {
    cv::Mat p1 = c.P1.clone(), p2 = c.P2.clone(), q = c.Q.clone();
    p1.col(3) *= t_scale;
    p2.col(3) *= t_scale;
    q.row(3) /= t_scale;
    out << "R1" << c.R1 << "R2" << c.R2 << "P1" << p1 << "P2" << p2 << "Q" << q;
  }
}

TEST_F(CalibFormats, OpenCvStorageReadsBackInYamlAndXml) {
  const stereo::Calibration c = raw_calibration();
  for (const char* name : {"stereo.yml", "stereo.xml", "stereo.json"}) {
    write_opencv(dir_ / name, c, true);
    auto back = read_calibration(dir_ / name);
    ASSERT_TRUE(back.has_value()) << name << ": " << back.status().message();
    EXPECT_FALSE(back->rectified);
    EXPECT_EQ(back->image_width, 640) << name;
    EXPECT_EQ(back->image_height, 480) << name;
    EXPECT_DOUBLE_EQ(back->rig().intrinsics.fx, c.rig().intrinsics.fx) << name;
    EXPECT_DOUBLE_EQ(back->rig().baseline_mm, c.rig().baseline_mm) << name;
    expect_same_mat(back->K2, c.K2, "M2");
    expect_same_mat(back->D1, c.D1, "D1");
    expect_same_mat(back->T, c.T, "T");
    expect_same_mat(back->R2, c.R2, "R2");
  }
}

TEST_F(CalibFormats, OpenCvStorageWithoutRectificationIsRectifiedOnReading) {
  const stereo::Calibration c = raw_calibration();
  write_opencv(dir_ / "stereo.yml", c, false);
  auto back = read_calibration(dir_ / "stereo.yml");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  // The same stereoRectify call as stereomap calibrate's default (zero disparity, alpha 0).
  expect_same_mat(back->P1, c.P1, "P1");
  expect_same_mat(back->P2, c.P2, "P2");
  expect_same_mat(back->R1, c.R1, "R1");
  EXPECT_NEAR(back->rig().baseline_mm, cv::norm(c.T), 1e-9);
}

TEST_F(CalibFormats, OpenCvStorageInMetresSaysSo) {
  const stereo::Calibration c = raw_calibration();
  write_opencv(dir_ / "metres.yml", c, true, 1e-3, "m");
  auto back = read_calibration(dir_ / "metres.yml");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_NEAR(back->rig().baseline_mm, c.rig().baseline_mm, 1e-9);
  expect_same_mat(back->T, c.T, "T");
  expect_same_mat(back->Q, c.Q, "Q");
  // Without T_unit the same file reads as a 0.06 mm rig, which is refused with the fix.
  write_opencv(dir_ / "metres.yml", c, true, 1e-3);
  EXPECT_EQ(error_of("metres.yml"),
            path("metres.yml") + ": T: the cameras are " +
                std::to_string(cv::norm(c.T) * 1e-3) +
                " mm apart; T is read in mm: add T_unit: m (or cm) if it is in metres");
}

TEST_F(CalibFormats, BadOpenCvStorageNamesTheKey) {
  const stereo::Calibration c = raw_calibration();
  {
    cv::FileStorage out((dir_ / "nosize.yml").string(), cv::FileStorage::WRITE);
    out << "M1" << c.K1 << "D1" << c.D1 << "M2" << c.K2 << "D2" << c.D2 << "R" << c.R << "T"
        << c.T;
  }
  EXPECT_EQ(error_of("nosize.yml"),
            path("nosize.yml") +
                ": no image size: add image_width and image_height (or imageSize: [width, "
                "height])");
  {
    cv::FileStorage out((dir_ / "partial.xml").string(), cv::FileStorage::WRITE);
    out << "image_width" << 640 << "image_height" << 480 << "M1" << c.K1 << "D1" << c.D1 << "M2"
        << c.K2 << "D2" << c.D2 << "R" << c.R << "T" << c.T << "R1" << c.R1 << "P1" << c.P1;
  }
  EXPECT_EQ(error_of("partial.xml"),
            path("partial.xml") + ": R1, R2, P1, P2: give all four or none (R2, P2 missing)");
  {
    cv::FileStorage out((dir_ / "nom2.yml").string(), cv::FileStorage::WRITE);
    out << "imageSize" << cv::Size(640, 480) << "M1" << c.K1 << "D1" << c.D1 << "R" << c.R;
  }
  EXPECT_EQ(error_of("nom2.yml"), path("nom2.yml") + ": M2: missing");
  {
    cv::FileStorage out((dir_ / "unit.yml").string(), cv::FileStorage::WRITE);
    out << "imageSize" << cv::Size(640, 480) << "T_unit" << "inch" << "M1" << c.K1 << "D1"
        << c.D1 << "M2" << c.K2 << "D2" << c.D2 << "R" << c.R << "T" << c.T;
  }
  EXPECT_EQ(error_of("unit.yml"), path("unit.yml") + ": T_unit = 'inch': must be mm, cm or m");
  write("broken.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<M1></opencv_storage>\n");
  EXPECT_NE(error_of("broken.xml").find(path("broken.xml") +
                                        ": not a valid OpenCV FileStorage file ("),
            std::string::npos);
}

// fuzz/calib_fuzzer: `rows: 100000` made cv::read allocate the matrix (80 GB here) before it
// read a number; one a little smaller took seconds and hundreds of MB. Refused before reading.
TEST_F(CalibFormats, HugeOpenCvMatrixSizeIsRefusedBeforeAllocating) {
  write("huge.yml",
        "%YAML:1.0\n---\nimage_width: 64\nimage_height: 48\nM1: !!opencv-matrix\n   rows: 100000\n"
        "   cols: 100000\n   dt: d\n   data: [ 50, 0, 31.5 ]\n");
  EXPECT_EQ(error_of("huge.yml"), path("huge.yml") + ": M1.rows: must be a whole number in [0, 16]");
  write("real.xml",
        "<?xml version=\"1.0\"?>\n<opencv_storage><image_width>64</image_width>"
        "<image_height>48</image_height><M1 type_id=\"opencv-matrix\"><rows>3</rows>"
        "<cols>1e9</cols><dt>d</dt><data>1 2 3</data></M1></opencv_storage>\n");
  EXPECT_EQ(error_of("real.xml"), path("real.xml") + ": M1.cols: must be a whole number in [0, 16]");
}

// fuzz/calib_fuzzer: OpenCV 4.6's FileStorage crashed (null read) on a truncated XML declaration,
// with or without NUL bytes; both are refused before OpenCV sees them.
TEST_F(CalibFormats, BrokenXmlThatCrashedOpenCvIsRefused) {
  const std::string xml_rule =
      ": not a valid OpenCV FileStorage file (XML without a complete "
      "<opencv_storage>...</opencv_storage>)";
  write("declaration.xml", "<?xml version=");
  EXPECT_EQ(error_of("declaration.xml"), path("declaration.xml") + xml_rule);
  write("unclosed.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<M1>");
  EXPECT_EQ(error_of("unclosed.xml"), path("unclosed.xml") + xml_rule);
  write("nul.xml", std::string("<?xml version=\0\0\"1.0\"?>\n<opencv_storage>\n</opencv_storage>\n",
                               59));
  EXPECT_EQ(error_of("nul.xml"),
            path("nul.xml") + ": not a valid OpenCV FileStorage file (a NUL byte: not text)");
}

// fuzz/calib_fuzzer findings 14 and 15: OpenCV 4.6's YAML parser aborted the whole process
// (std::terminate: it rethrows out of a noexcept frame) on `%` and 0xff bytes before "YAML:1.0",
// and on a key `:data:` in a matrix, which passed every check made on the text first. A YAML file
// is now read by yaml-cpp; OpenCV's parser only reads its own output of the checked keys.
TEST_F(CalibFormats, YamlThatAbortedOpenCvsParserIsReadWithoutIt) {
  write("directive.yaml", "%" + std::string(90, '\xff') +
                              "YAML:1.0\n---\nimage_width: 64\nM1: !!opencv-matrix\n   rows: 3\n"
                              "   cols: 3\n   dt: d\n   data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n");
  EXPECT_EQ(error_of("directive.yaml"),
            path("directive.yaml") + ": image_height: must be a whole number of pixels");
  const std::string m1_head =
      "%YAML:1.0\n---\nimage_width: 64\nimage_height: 48\nM1: !!opencv-matrix\n   rows: 3\n"
      "   cols: 3\n   dt: d\n";
  write("colon-key.yaml", m1_head + "   :data: [ 50, 0, 31.5, 0, 50, 23.5, 0, 0, 1 ]\n");
  EXPECT_EQ(error_of("colon-key.yaml"),
            path("colon-key.yaml") +
                ": M1: not a matrix (an opencv-matrix with rows, cols, dt and data)");
  // The shapes the copy refuses, each by the key's name.
  write("short.yaml", m1_head + "   data: [ 50, 0, 31.5 ]\n");
  EXPECT_EQ(error_of("short.yaml"),
            path("short.yaml") + ": M1: not a matrix (an opencv-matrix with rows, cols, dt and data)");
  write("channels.yaml", "image_width: 64\nimage_height: 48\nM1: !!opencv-matrix\n   rows: 1\n"
                         "   cols: 3\n   dt: 3d\n   data: [ 1, 2, 3 ]\n");
  EXPECT_EQ(error_of("channels.yaml"),
            path("channels.yaml") + ": M1: not a matrix (an opencv-matrix with rows, cols, dt and data)");
  write("unit.yaml", m1_head + "   data: [ 50, 0, 31.5, 0, 50, 23.5, 0, 0, 1 ]\nT_unit: \"a\\nb\"\n");
  EXPECT_EQ(error_of("unit.yaml"), path("unit.yaml") + ": T_unit = '...': must be mm, cm or m");
  write("size.yaml", "imageSize: [ 64.5, 48 ]\nM1: !!opencv-matrix\n   rows: 1\n   cols: 1\n"
                     "   dt: d\n   data: [ 1 ]\n");
  EXPECT_EQ(error_of("size.yaml"), path("size.yaml") + ": imageSize[0]: must be a whole number of pixels");
}

TEST_F(CalibFormats, AFileInNoFormatNamesTheFormatsTried) {
  const std::string rule =
      ": not a calibration in any format stereomap reads (tried stereomap calib.yaml: no "
      "'rectified'; ROS camera_info: no 'camera_matrix' and 'projection_matrix'; OpenCV stereo "
      "FileStorage: no 'M1'); see docs/formats.md#calibration-formats";
  write("poses.yaml", "image_width: 640\nimage_height: 480\nfx: 500\n");
  EXPECT_EQ(error_of("poses.yaml"), path("poses.yaml") + rule);
  // OpenCV's single-camera sample: a camera_matrix but no projection, so not camera_info.
  {
    cv::FileStorage out((dir_ / "mono.yml").string(), cv::FileStorage::WRITE);
    out << "image_width" << 640 << "image_height" << 480 << "camera_matrix"
        << cv::Mat::eye(3, 3, CV_64F);
  }
  EXPECT_EQ(error_of("mono.yml"), path("mono.yml") + rule);
  write("list.yaml", "- 1\n- 2\n");
  EXPECT_EQ(error_of("list.yaml"), path("list.yaml") + rule);
}

}  // namespace
}  // namespace stereomap::io
