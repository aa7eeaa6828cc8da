// In-process tests of Pipeline and of the frame loop (runner.h) with its sinks (sinks.h), on
// frames made here: a textured wall facing the camera at a known disparity.

#include "stereomap/pipeline/runner.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "stereomap/io/plane_data.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
constexpr double kFx = 277.0;  // 60 degrees across 320 px
constexpr double kBaselineMm = 90.0;

StereoRig test_rig() {
  StereoRig rig;
  rig.intrinsics = {kFx, kFx, kWidth / 2.0, kHeight / 2.0, kWidth, kHeight};
  rig.baseline_mm = kBaselineMm;
  return rig;
}

Mount test_mount() {
  Mount m;
  m.height_mm = 400.0;
  return m;
}

// A wall of random texture facing the camera at disparity `d` px everywhere, so at range
// fx·B / d. right(x) = left(x + d)'s texture: left pixel x matches right pixel x − d.
io::StereoFrame wall_frame(long index, int d, Pose2D odometry = {}) {
  cv::RNG rng(static_cast<std::uint64_t>(1234 + index));
  cv::Mat wide(kHeight, kWidth + d, CV_8U);
  rng.fill(wide, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(wide, wide, cv::Size(3, 3), 0.7);
  io::StereoFrame f;
  f.index = index;
  f.time_s = 0.1 * static_cast<double>(index);
  f.left = wide(cv::Rect(0, 0, kWidth, kHeight)).clone();
  f.right = wide(cv::Rect(d, 0, kWidth, kHeight)).clone();
  f.odometry = odometry;
  f.name = "frame " + std::to_string(index);
  return f;
}

// Frames from memory; an entry without a frame is a frame that cannot be read.
class ListSource final : public io::FrameSource {
 public:
  explicit ListSource(std::vector<Expected<io::StereoFrame>> frames) : frames_(std::move(frames)) {}
  Expected<std::optional<io::StereoFrame>> next() override {
    if (next_ >= frames_.size()) return std::optional<io::StereoFrame>{};
    auto& f = frames_[next_++];
    if (!f) return f.status();
    return std::optional<io::StereoFrame>(*f);
  }
  [[nodiscard]] long size() const override { return static_cast<long>(frames_.size()); }

 private:
  std::vector<Expected<io::StereoFrame>> frames_;
  std::size_t next_ = 0;
};

std::vector<Expected<io::StereoFrame>> walls(int n, int d = 16) {
  std::vector<Expected<io::StereoFrame>> frames;
  for (int i = 0; i < n; ++i) frames.emplace_back(wall_frame(i, d));
  return frames;
}

Pipeline default_pipeline(int checkpoint_every_frames = 50) {
  auto config = preset("default");
  EXPECT_TRUE(config) << config.status().message();
  config->checkpoint_every_frames = checkpoint_every_frames;
  auto p = Pipeline::create(*config, test_rig(), test_mount());
  EXPECT_TRUE(p) << p.status().message();
  return std::move(*p);
}

TEST(PipelineInProcess, AWallFacingTheCameraIsMappedAtItsRange) {
  Pipeline p = default_pipeline();
  FrameResult r;
  const int d = 16;
  ASSERT_TRUE(p.process(wall_frame(0, d), r));
  const double range_mm = kFx * kBaselineMm / d;  // 1558 mm ahead (+x), the robot at the origin
  const mapping::CellBox box = p.detections().bounds();
  ASSERT_FALSE(box.empty());
  const double cell_mm = p.config().grid.resolution_mm;
  int hit = 0;
  for (int y = box.min_y; y <= box.max_y; ++y) {
    for (int x = box.min_x; x <= box.max_x; ++x) {
      if (p.detections().hits({x, y}) == 0) continue;
      ++hit;
      // Every detection lies on the wall, in the cell column of its range (measured: all 18
      // in column 15, 1500-1600 mm), none nearer or farther.
      EXPECT_NEAR((x + 0.5) * cell_mm, range_mm, cell_mm) << x << "," << y;
    }
  }
  // The wall spans 2·range·tan(30°) = 1.8 m of the view: 18 cells of 100 mm; measured 18.
  EXPECT_GE(hit, 15);
  EXPECT_EQ(r.stage_ms.count("match"), 1u);
  EXPECT_FALSE(r.vision.planes.empty());
}

// Records what the loop asks of a sink, in order.
class RecordingSink final : public FrameSink {
 public:
  std::vector<std::string> calls;
  long fail_at = -1;  // the frame number whose frame() fails
  OnFailure failure_kind = OnFailure::kAbort;
  long intermediates_for = -1;
  bool got_intermediates = false;

  [[nodiscard]] bool wants_intermediates(long index) const override {
    return index == intermediates_for;
  }
  Status frame(const MappedFrame& f) override {
    calls.push_back("frame " + std::to_string(f.number) + " (input " +
                    std::to_string(f.frame.index) + ")");
    if (f.frame.index == intermediates_for) got_intermediates = f.result.vision.intermediates.has_value();
    if (f.number == fail_at) return Status::error("sink failed at " + std::to_string(f.number));
    return Status::ok();
  }
  Status checkpoint(const RunProgress& p) override {
    calls.push_back("checkpoint " + std::to_string(p.path.size()));
    return Status::ok();
  }
  Status finish() override {
    calls.push_back("finish");
    return Status::ok();
  }
  void summarize(nlohmann::json& j) override {
    calls.push_back("summarize");
    j["recorded"] = true;
  }
  [[nodiscard]] OnFailure on_failure() const override { return failure_kind; }
};

class RunnerTest : public io::testing::TempDirTest {
 protected:
  RunnerTest() : TempDirTest("stereomap_runner_test_") {}
  RunOptions options(RecordingSink& sink) const {
    RunOptions o;
    o.outdir = dir_ / "run";
    o.progress = false;
    o.sinks = {&sink};
    return o;
  }
};

TEST_F(RunnerTest, SinksSeeEveryFrameThenCheckpointsThenFinishOnceBeforeTheLastCheckpoint) {
  Pipeline p = default_pipeline(/*checkpoint_every_frames=*/2);
  auto frames = walls(5);
  frames[1] = Status::error("left/000001.png: cannot read");
  ListSource source(std::move(frames));
  RecordingSink sink;
  std::vector<std::string> warnings;
  RunOptions o = options(sink);
  o.on_warning = [&](const std::string& m) { warnings.push_back(m); };
  auto summary = run(p, source, o);
  ASSERT_TRUE(summary) << summary.status().message();
  // The bad frame (input 1) is skipped and not counted: map.cd's numbers run on.
  const std::vector<std::string> expected = {
      "frame 0 (input 0)", "frame 1 (input 2)", "checkpoint 2", "frame 2 (input 3)",
      "frame 3 (input 4)", "checkpoint 4", "finish", "checkpoint 4", "summarize"};
  EXPECT_EQ(sink.calls, expected);
  EXPECT_EQ(summary->frames, 4);
  EXPECT_EQ(summary->skipped, 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "frame 1: left/000001.png: cannot read");
  EXPECT_EQ(summary->json.value("recorded", false), true);
  EXPECT_EQ(summary->json["frames"], 4);
  // The run's own sinks wrote their files: map.cd holds the four frames, the maps exist.
  auto cd = io::read_plane_data(dir_ / "run" / "map.cd");
  ASSERT_TRUE(cd) << cd.status().message();
  EXPECT_EQ(cd->frames.size(), 4u);
  EXPECT_FALSE(cd->frames[0].objects.empty());
  for (const char* f : {"map.pgm", "map.yaml", "detections.pgm", "map.png", "summary.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / "run" / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir_ / "run" / "sonar.sd"));  // no frame had sonar
}

TEST_F(RunnerTest, AnAbortingSinkFailureReturnsAtOnceAndKeepsMapCdsFrames) {
  Pipeline p = default_pipeline();
  ListSource source(walls(4));
  RecordingSink sink;
  sink.fail_at = 1;
  auto summary = run(p, source, options(sink));
  ASSERT_FALSE(summary);
  EXPECT_EQ(summary.status().message(), "sink failed at 1");
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"frame 0 (input 0)", "frame 1 (input 1)"}));
  // map.cd (the first sink) has both frames, flushed; nothing was finished or summarised.
  auto cd = io::read_plane_data(dir_ / "run" / "map.cd");
  ASSERT_TRUE(cd) << cd.status().message();
  EXPECT_EQ(cd->frames.size(), 2u);
  EXPECT_FALSE(fs::exists(dir_ / "run" / "summary.json"));
}

TEST_F(RunnerTest, AStoppingSinkFailureEndsTheRunAsAStopDoes) {
  Pipeline p = default_pipeline();
  ListSource source(walls(4));
  RecordingSink sink;
  sink.fail_at = 1;
  sink.failure_kind = FrameSink::OnFailure::kStopRun;
  auto summary = run(p, source, options(sink));
  ASSERT_FALSE(summary);
  EXPECT_EQ(summary.status().message(), "sink failed at 1");
  EXPECT_EQ(sink.calls, (std::vector<std::string>{"frame 0 (input 0)", "frame 1 (input 1)",
                                                  "finish", "checkpoint 2", "summarize"}));
  std::ifstream in(dir_ / "run" / "summary.json");
  ASSERT_TRUE(in);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["frames"], 2);
}

TEST_F(RunnerTest, OnlyTheFramesASinkAsksForKeepTheirIntermediates) {
  Pipeline p = default_pipeline();
  ListSource source(walls(3));
  RecordingSink sink;
  sink.intermediates_for = 2;
  RunOptions o = options(sink);
  o.debug_dir = dir_ / "debug";
  o.debug_frames = {1};
  ASSERT_TRUE(run(p, source, o));
  EXPECT_TRUE(sink.got_intermediates);
  // The debug sink asked for frame 1 only (and the recording sink for frame 2).
  EXPECT_TRUE(fs::exists(dir_ / "debug" / "000001_left.png"));
  EXPECT_FALSE(fs::exists(dir_ / "debug" / "000000_left.png"));
  EXPECT_FALSE(fs::exists(dir_ / "debug" / "000002_left.png"));
}

TEST_F(RunnerTest, SonarReadingsStartSonarSdAtTheFirstFrameThatHasThem) {
  Pipeline p = default_pipeline();
  auto frames = walls(3);
  for (int i = 1; i < 3; ++i) frames[i]->sonar_mm.assign(16, 1500.0);
  ListSource source(std::move(frames));
  RecordingSink sink;
  auto summary = run(p, source, options(sink));
  ASSERT_TRUE(summary) << summary.status().message();
  EXPECT_TRUE(summary->sonar);
  EXPECT_EQ(summary->json["sonar"], true);
  EXPECT_EQ(summary->stages.count("sonar"), 1u);
  EXPECT_TRUE(fs::exists(dir_ / "run" / "sonar.sd"));
  EXPECT_TRUE(fs::exists(dir_ / "run" / "sonar.pgm"));
}

// A caller's sink: sees each frame only once map.cd holds it (flushed), and the path at each
// checkpoint.
class CdWatchingSink final : public FrameSink {
 public:
  explicit CdWatchingSink(fs::path cd) : cd_(std::move(cd)) {}
  Status frame(const MappedFrame& f) override {
    seen.push_back(f.frame.index);
    auto cd = io::read_plane_data(cd_);
    cd_frames_when_seen = cd ? static_cast<long>(cd->frames.size()) : -2;
    return Status::ok();
  }
  Status checkpoint(const RunProgress& progress) override {
    ++checkpoints;
    EXPECT_EQ(progress.path.size(), 3u);
    return Status::ok();
  }
  std::vector<long> seen;
  long cd_frames_when_seen = -1;
  int checkpoints = 0;

 private:
  fs::path cd_;
};

TEST_F(RunnerTest, MapCdSyncsAndTheCallersSinksSeeFramesInOrder) {
  auto config = preset("default");
  ASSERT_TRUE(config);
  config->cd_sync_every_frames = 1;
  auto p = Pipeline::create(*config, test_rig(), test_mount());
  ASSERT_TRUE(p);
  ListSource source(walls(3));
  RecordingSink sink;
  RunOptions o = options(sink);
  CdWatchingSink watcher(dir_ / "run" / "map.cd");
  o.sinks.push_back(&watcher);
  ASSERT_TRUE(run(*p, source, o));
  EXPECT_EQ(watcher.seen, (std::vector<long>{0, 1, 2}));
  EXPECT_EQ(watcher.cd_frames_when_seen, 3);
  EXPECT_EQ(watcher.checkpoints, 1);  // the last one only: 3 frames < checkpoint_every_frames
}

}  // namespace
}  // namespace stereomap::pipeline
