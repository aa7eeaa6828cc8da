#include <gtest/gtest.h>


#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "stereomap/core/stderr_lock.h"
#include "stereomap/io/images.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class ImagesTest : public testing::TempDirTest {
 protected:
  ImagesTest() : TempDirTest("stereomap_images_test_") {}
};

TEST_F(ImagesTest, MissingAndCorruptFilesNameTheFile) {
  auto missing = read_gray(dir_ / "nope.png");
  ASSERT_FALSE(missing.has_value());
  EXPECT_NE(missing.status().message().find("nope.png: no such file"), std::string::npos);
  std::ofstream(dir_ / "bad.png") << "not a png at all";
  auto bad = read_gray(dir_ / "bad.png");
  ASSERT_FALSE(bad.has_value());
  // Bytes of no format we read are refused before any decoder sees them.
  EXPECT_NE(bad.status().message().find(
                "bad.png: not an image format stereomap reads (PNG, JPEG, PNM, PFM, BMP)"),
            std::string::npos);
  // fuzz/image_fuzzer: 36 bytes that OpenCV took for another format and allocated 690 MB for.
  std::string odd = "/12";
  odd += std::string(32, '\x1d');
  odd += '\x01';
  std::ofstream(dir_ / "odd.img", std::ios::binary) << odd;
  auto o = read_gray(dir_ / "odd.img");
  ASSERT_FALSE(o.has_value());
  EXPECT_NE(o.status().message().find("odd.img: not an image format"), std::string::npos);
  EXPECT_FALSE(read_gray(dir_).has_value());
}

// A PNG cut short or with a broken chunk: libpng's own words become the detail of our one line
// and nothing else reaches stderr (it printed "libpng error: Read Error" before ours).
TEST_F(ImagesTest, CorruptPngIsOneLineAndLibpngSaysNothingOnStderr) {
  cv::Mat img(40, 60, CV_8UC1);
  cv::randu(img, 0, 255);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", img, png));
  std::ofstream(dir_ / "cut.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size() / 2));
  std::vector<uchar> broken = png;
  for (std::size_t i = 60; i < 80 && i < broken.size(); ++i) broken[i] ^= 0x5a;
  std::ofstream(dir_ / "crc.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(broken.data()), static_cast<std::streamsize>(broken.size()));
  for (const char* name : {"cut.png", "crc.png"}) {
    ::testing::internal::CaptureStderr();
    auto r = read_gray(dir_ / name);
    const std::string printed = ::testing::internal::GetCapturedStderr();
    ASSERT_FALSE(r.has_value()) << name;
    EXPECT_EQ(printed, "") << name;
    const std::string& m = r.status().message();
    EXPECT_NE(m.find(std::string(name) + ": cannot decode image (corrupt or unsupported format: libpng"),
              std::string::npos)
        << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  // A good image still reads, and stderr still works after the captures.
  ASSERT_TRUE(cv::imwrite((dir_ / "good.png").string(), img));
  EXPECT_TRUE(read_gray(dir_ / "good.png").has_value());
}

// OpenCV 4.6 decodes PFM only from a file: imdecode writes the bytes to
// $OPENCV_TEMP_PATH/__opencv_temp.XXXXXX (default /tmp) and, when the header states more data
// than the file holds, throws past its own remove(), so every such frame left a file behind
// (114 of them in /tmp after the fuzz runs: finding 18). PFM goes through a temporary file of
// ours, removed on every path; nothing is left in either directory, and the frame is refused.
TEST_F(ImagesTest, CorruptPfmLeavesNoTemporaryFileBehind) {
  const fs::path tmp = dir_ / "tmp";
  fs::create_directories(tmp);
  const std::string saved_tmpdir = std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "";
  const bool had_tmpdir = std::getenv("TMPDIR") != nullptr;
  ::setenv("OPENCV_TEMP_PATH", tmp.c_str(), 1);
  ::setenv("TMPDIR", tmp.c_str(), 1);
  // The fuzz input that leaked: "Pf 4x255", scale 255, 12 bytes of the 4 080 it promises.
  const std::string cut("Pf\n4 \n255\n\x00\x40\x80\xfb\x00\x40\x80\xff\x00\x40\x80\xff", 22);
  auto r = decode_gray(cut, "cut.pfm");
  // A good PFM still decodes (through the same temporary file).
  cv::Mat f(3, 5, CV_32FC1, cv::Scalar(0.25f));
  std::vector<uchar> pfm;
  ASSERT_TRUE(cv::imencode(".pfm", f, pfm));
  std::ofstream(dir_ / "good.pfm", std::ios::binary)
      .write(reinterpret_cast<const char*>(pfm.data()), static_cast<std::streamsize>(pfm.size()));
  auto good = read_unchanged(dir_ / "good.pfm");
  ::unsetenv("OPENCV_TEMP_PATH");
  if (had_tmpdir) {
    ::setenv("TMPDIR", saved_tmpdir.c_str(), 1);
  } else {
    ::unsetenv("TMPDIR");
  }
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.status().message().find("cut.pfm: cannot decode image"), std::string::npos)
      << r.status().message();
  EXPECT_EQ(r.status().message().find('\n'), std::string::npos) << r.status().message();
  ASSERT_TRUE(good.has_value()) << good.status().message();
  EXPECT_EQ(good->rows, 3);
  EXPECT_EQ(good->cols, 5);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(tmp)) left.push_back(e.path().filename().string());
  EXPECT_TRUE(left.empty()) << left.front();
}

// RunE2E's skipped-frame line went missing now and then under load: `run` reads frames ahead on
// a second thread, and a line printed while that thread decoded (fd 2 pointed at the capture
// file) was lost in the capture. Every line written with print_stderr_line() arrives, and each
// decode still reports libpng's own words, not ours.
TEST_F(ImagesTest, LinesPrintedWhileAnotherThreadDecodesAreNotCaptured) {
  cv::Mat img(40, 60, CV_8UC1);
  cv::randu(img, 0, 255);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", img, png));
  for (std::size_t i = 60; i < 80 && i < png.size(); ++i) png[i] ^= 0x5a;
  std::ofstream(dir_ / "crc.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  // The decoder decodes kDecodes times; lines are written for as long as it runs (and at least
  // one after its first decode has begun), so that the two always overlap.
  constexpr int kDecodes = 50;
  ::testing::internal::CaptureStderr();
  std::atomic<bool> started{false}, done{false};
  std::atomic<int> decoded{0}, with_libpng{0};
  std::thread decoder([&] {
    for (int k = 0; k < kDecodes; ++k) {
      started = true;
      auto r = read_gray(dir_ / "crc.png");
      ++decoded;
      if (!r && r.status().message().find("libpng") != std::string::npos) ++with_libpng;
    }
    done = true;
  });
  while (!started) std::this_thread::yield();
  int written = 0;
  do {
    print_stderr_line("line " + std::to_string(written++));
    std::this_thread::yield();
  } while (!done);
  decoder.join();
  const std::string printed = ::testing::internal::GetCapturedStderr();
  int lines = 0;
  for (const char c : printed) lines += c == '\n';
  EXPECT_EQ(lines, written) << printed.substr(0, 200);
  EXPECT_NE(printed.find("line " + std::to_string(written - 1) + "\n"), std::string::npos);
  EXPECT_EQ(decoded.load(), kDecodes);
  EXPECT_EQ(with_libpng.load(), decoded.load());
}

// Headers that claim a huge image are refused before OpenCV allocates for them.
TEST_F(ImagesTest, HeadersOverThePixelLimitAreRefusedBeforeDecoding) {
  std::ofstream(dir_ / "big.pgm", std::ios::binary) << "P5\n# a comment\n100000 100000\n255\n";
  auto pgm = read_unchanged(dir_ / "big.pgm");
  ASSERT_FALSE(pgm.has_value());
  EXPECT_EQ(pgm.status().message(),
            (dir_ / "big.pgm").string() +
                ": image is 100000 x 100000 pixels, more than the limit of 67108864 "
                "(docs/formats.md#limits)");
  cv::Mat img(4, 4, CV_8UC1, cv::Scalar(7));
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", img, png));
  // IHDR width and height (big-endian, bytes 16..23) set to 60000 x 60000.
  for (int i : {16, 20}) {
    png[static_cast<std::size_t>(i)] = 0;
    png[static_cast<std::size_t>(i) + 1] = 0;
    png[static_cast<std::size_t>(i) + 2] = 0xea;
    png[static_cast<std::size_t>(i) + 3] = 0x60;
  }
  std::ofstream(dir_ / "big.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  auto p = read_gray(dir_ / "big.png");
  ASSERT_FALSE(p.has_value());
  EXPECT_NE(p.status().message().find("image is 60000 x 60000 pixels, more than the limit"),
            std::string::npos);
  // fuzz/map_yaml finding 13: 0xffffffff x 0xffffffff overflowed the 64-bit product (UB).
  for (std::size_t i = 16; i < 24; ++i) png[i] = 0xff;
  std::ofstream(dir_ / "huge.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  auto huge = read_gray(dir_ / "huge.png");
  ASSERT_FALSE(huge.has_value());
  EXPECT_NE(huge.status().message().find("image is 4294967295 x 4294967295 pixels, more than"),
            std::string::npos)
      << huge.status().message();
  // A BMP height of -2^31 (top-down rows): its absolute value was undefined as an int32.
  std::string bmp = "BM" + std::string(24, '\0');
  bmp[18] = 1;
  bmp[25] = static_cast<char>(0x80);
  std::ofstream(dir_ / "tall.bmp", std::ios::binary) << bmp;
  auto tall = read_gray(dir_ / "tall.bmp");
  ASSERT_FALSE(tall.has_value());
  EXPECT_NE(tall.status().message().find("image is 1 x 2147483648 pixels, more than"),
            std::string::npos)
      << tall.status().message();
  // fuzz/image finding 16: a PNM header our parser could not finish went to OpenCV's, which
  // read a huge height out of it.
  std::ofstream(dir_ / "odd.pgm", std::ios::binary) << "P5\n000400&000999999.990";
  auto odd = read_unchanged(dir_ / "odd.pgm");
  ASSERT_FALSE(odd.has_value());
  EXPECT_EQ(odd.status().message(), (dir_ / "odd.pgm").string() +
                                        ": not a valid PNM image (its header has no width and "
                                        "height)");
  // Within the limit, the same header check lets it through.
  std::ofstream(dir_ / "ok.pgm", std::ios::binary) << "P5\n2 1\n255\n" << std::string("\x01\x02");
  auto ok = read_unchanged(dir_ / "ok.pgm");
  ASSERT_TRUE(ok.has_value()) << ok.status().message();
  EXPECT_EQ(ok->cols, 2);
}

TEST_F(ImagesTest, ColourIsConvertedToGray) {
  cv::Mat bgr(4, 6, CV_8UC3, cv::Scalar(10, 200, 30));
  ASSERT_TRUE(cv::imwrite((dir_ / "c.png").string(), bgr));
  auto g = read_gray(dir_ / "c.png");
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->type(), CV_8UC1);
  EXPECT_EQ(g->cols, 6);
}

TEST_F(ImagesTest, DisparityPngRoundTripsWithKittiScale) {
  Disparity d(7, 3, 0);
  d(1, 1) = 5;
  d(6, 2) = 70;
  ASSERT_TRUE(write_disparity_png(dir_ / "d.png", d.view()).is_ok());
  cv::Mat raw = cv::imread((dir_ / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<std::uint16_t>(1, 1), 5 * 256);
  auto back = read_disparity(dir_ / "d.png");
  ASSERT_TRUE(back.has_value());
  EXPECT_FLOAT_EQ(back->at<float>(2, 6), 70.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 0), 0.0f);
  auto third = read_disparity(dir_ / "d.png", 2.0);
  EXPECT_FLOAT_EQ(third->at<float>(2, 6), 35.0f);
}

TEST_F(ImagesTest, FloatDisparityInvalidBecomesZero) {
  cv::Mat f(1, 3, CV_32FC1);
  f.at<float>(0, 0) = -1.0f;
  f.at<float>(0, 1) = std::numeric_limits<float>::quiet_NaN();
  f.at<float>(0, 2) = 2.5f;
  ASSERT_TRUE(write_disparity_png(dir_ / "f.png", f).is_ok());
  auto back = read_disparity(dir_ / "f.png");
  EXPECT_FLOAT_EQ(back->at<float>(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(back->at<float>(0, 2), 2.5f);
}

TEST_F(ImagesTest, WriteNeedsKnownExtension) {
  cv::Mat m(2, 2, CV_8UC1, cv::Scalar(1));
  EXPECT_FALSE(write_image(dir_ / "noext", m));
  EXPECT_FALSE(write_image(dir_ / "x.unknownext", m));
  EXPECT_TRUE(write_image(dir_ / "x.pgm", m));
}

TEST(DecodeGray, DecodesInMemoryAndNamesWhatItWasGiven) {
  cv::Mat gray(6, 7, CV_8UC1, cv::Scalar(3));
  gray.at<std::uint8_t>(2, 5) = 250;
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", gray, png));
  auto back = decode_gray(std::string_view(reinterpret_cast<const char*>(png.data()), png.size()),
                          "x.bag: /left at 1.0 s");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_EQ(cv::countNonZero(*back != gray), 0);
  auto bad = decode_gray("not an image", "x.bag: /left at 1.0 s");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.status().message(),
            "x.bag: /left at 1.0 s: not an image format stereomap reads (PNG, JPEG, PNM, PFM, BMP)");
  // A PNG cut short: the decoder's reason is the detail of the one line.
  auto cut = decode_gray(std::string_view(reinterpret_cast<const char*>(png.data()), 40), "cut");
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.status().message().rfind("cut: cannot decode image", 0), 0u) << cut.status().message();
}

}  // namespace
}  // namespace stereomap::io
