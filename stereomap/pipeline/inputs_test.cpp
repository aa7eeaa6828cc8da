#include "stereomap/pipeline/inputs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/videoio.hpp>

namespace stereomap::pipeline {
namespace {

namespace fs = std::filesystem;

// A side-by-side video whose frame k is a flat gray of 40·(k + 1) on the left half.
fs::path write_video(const fs::path& dir, int frames) {
  fs::create_directories(dir);
  const fs::path video = dir / "sbs.avi";
  cv::VideoWriter w(video.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                    cv::Size(64, 32), true);
  EXPECT_TRUE(w.isOpened());
  for (int k = 0; k < frames; ++k) {
    cv::Mat frame(32, 64, CV_8UC3, cv::Scalar(0, 0, 0));
    frame(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar::all(40.0 * (k + 1)));
    w.write(frame);
  }
  return video;
}

// fuzz/poses_csv_fuzzer: a field with a carriage return (and a NUL) was quoted as it was, so the
// "one line" error brought a line break with it. Trailing junk after a number ("2x") was taken
// for the number; a CRLF line end is still fine.
TEST(ReadPosesCsv, BadFieldsAreQuotedOnOneLineAndTrailingJunkIsRefused) {
  const fs::path dir = fs::temp_directory_path() / "stereomap_inputs_poses_fields";
  fs::create_directories(dir);
  const fs::path poses = dir / "poses.csv";
  auto error_of = [&](std::string_view text) {
    std::ofstream(poses, std::ios::binary).write(text.data(), static_cast<long>(text.size()));
    auto read = read_poses_csv(poses);
    return read ? std::string("(accepted)") : read.status().message();
  };
  constexpr char kControl[] = "frame,time_s,x_mm,y_mm,theta_deg\n0,0.0,x\r\0y,0,0\n";
  EXPECT_EQ(error_of({kControl, sizeof kControl - 1}),
            poses.string() + ":2: x_mm = \"x\\r\\x00y\": not a finite number");
  EXPECT_EQ(error_of("0,0.0,2x,0,0\n"), poses.string() + ":1: x_mm = \"2x\": not a finite number");
  EXPECT_EQ(error_of("frame,time_s,x_mm,y_mm,theta_deg\r\n0,0.0,2,0,0\r\n"), "(accepted)");
  EXPECT_EQ(error_of("0,0.0,2,0\n"),
            poses.string() + ":1: has 4 fields, needs frame,time_s,x_mm,y_mm,theta_deg");
  fs::remove_all(dir);
}

// The CSV rules (docs/formats.md#csv-files): a header that names the columns places them (in
// any order, below comments); one with other names, or none, leaves them the first five, as
// before; fields after those are not read.
TEST(ReadPosesCsv, ColumnsByHeaderNameOrElseInOrder) {
  const fs::path dir = fs::temp_directory_path() / "stereomap_inputs_poses_columns";
  fs::create_directories(dir);
  const fs::path poses = dir / "poses.csv";
  auto read = [&](std::string_view text) {
    std::ofstream(poses, std::ios::binary).write(text.data(), static_cast<long>(text.size()));
    return read_poses_csv(poses);
  };
  auto named = read("# odometry\n\ntheta_deg,x_mm,y_mm,frame,time_s\n90,10,20,0,0.0 # start\n"
                    "180,+11, 21 ,1,0.1");
  ASSERT_TRUE(named.has_value()) << named.status().message();
  ASSERT_EQ(named->size(), 2u);
  EXPECT_DOUBLE_EQ((*named)[0].x_mm, 10);
  EXPECT_DOUBLE_EQ((*named)[0].y_mm, 20);
  EXPECT_NEAR((*named)[0].theta_rad, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ((*named)[1].x_mm, 11);
  EXPECT_DOUBLE_EQ((*named)[1].y_mm, 21);
  for (std::string_view text : {"frame,t,x,y,theta\n0,0.0,10,20,90,junk\n",
                                "0,0.0,10,20,90,,,\n"}) {
    auto in_order = read(text);
    ASSERT_TRUE(in_order.has_value()) << in_order.status().message();
    ASSERT_EQ(in_order->size(), 1u) << text;
    EXPECT_DOUBLE_EQ((*in_order)[0].x_mm, 10) << text;
    EXPECT_DOUBLE_EQ((*in_order)[0].y_mm, 20) << text;
    EXPECT_NEAR((*in_order)[0].theta_rad, M_PI / 2, 1e-12) << text;
  }
  fs::remove_all(dir);
}

// The frame read ahead for the image size is the first one the run gets, and none is lost.
TEST(OpenInput, VideoStartsWithItsFirstFrameAndKeepsEveryFrame) {
  const fs::path dir = fs::temp_directory_path() / "stereomap_inputs_video";
  fs::remove_all(dir);
  const fs::path video = write_video(dir, 4);
  auto config = preset("default");
  ASSERT_TRUE(config.has_value());
  config->camera.use = true;
  config->camera.fx = config->camera.fy = 50;
  config->camera.cx = 15.5;
  config->camera.cy = 15.5;
  config->camera.baseline_mm = 90;
  auto in = open_input({{video.string()}, {}, {}}, *config);
  ASSERT_TRUE(in.has_value()) << in.status().message();
  EXPECT_EQ(in->kind, "video");
  EXPECT_EQ(in->rig.intrinsics.width, 32);
  EXPECT_EQ(in->rig.intrinsics.height, 32);
  for (int k = 0; k < 4; ++k) {
    auto f = in->source->next();
    ASSERT_TRUE(f.has_value() && f->has_value()) << "frame " << k;
    EXPECT_EQ((*f)->index, k);
    EXPECT_NEAR(cv::mean((*f)->left)[0], 40.0 * (k + 1), 6.0) << "frame " << k;  // MJPG is lossy
  }
  auto end = in->source->next();
  ASSERT_TRUE(end.has_value());
  EXPECT_FALSE(end->has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereomap::pipeline
