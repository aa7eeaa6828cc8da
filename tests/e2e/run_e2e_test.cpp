// End-to-end tests of `stereomap run` (and `simulate`, `demo`'s building blocks) through the
// built binary: determinism, crash safety, every input error path, the KITTI layout.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/map_export.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/io/ros_map.h"
#include "tests/cli_run.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;

// Waits (up to 60 s) until `cd` holds at least `frames` whole frames.
void wait_for_frames(const fs::path& cd, std::size_t frames) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    auto f = io::read_plane_data(cd);
    if (f.has_value() && f->frames.size() >= frames) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// One simulated corridor data set shared by the tests (simulated once per process).
class RunE2E : public SimulatedCorridorSuite<RunE2E> {
 public:
  static constexpr const char* kFolder = "stereomap_e2e";
  static constexpr int kFrames = 40;
};

TEST_F(RunE2E, WritesEveryOutputAndTheSummary) {
  const fs::path out = root_ / "run1";
  Result r = run_cli("run " + data_.string() + " -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"map.cd", "map.pgm", "map.yaml", "detections.pgm", "detections.yaml",
                        "map.png", "summary.json", "sonar.sd", "sonar.pgm", "gt/map.pgm",
                        "gt/visible.pgm"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_EQ(cd->frames.size(), 40u);
  EXPECT_FALSE(cd->truncated);
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["frames"], 40);
  EXPECT_GT(summary["fps"].get<double>(), 0);
  EXPECT_GT(summary["bytes_per_frame"].get<double>(), 0);
  EXPECT_TRUE(summary["stages"].contains("match"));
  EXPECT_TRUE(summary["stages"]["frame"].contains("p99_ms"));
  EXPECT_EQ(summary["settings"]["preset"], "default");
  // Thumbnails are off by default.
  EXPECT_FALSE(summary.contains("thumbnails"));
  EXPECT_FALSE(fs::exists(out / "thumbs"));
  auto map = io::read_ros_map(out / "map.yaml");
  ASSERT_TRUE(map.has_value()) << map.status().message();
  int occupied = 0;
  for (int y = 0; y < map->cells.height(); ++y)
    for (int x = 0; x < map->cells.width(); ++x) occupied += map->cells(x, y) == io::kPgmOccupied;
  EXPECT_GT(occupied, 0);
}

TEST_F(RunE2E, SameInputSameBytes) {
  const fs::path a = root_ / "same_a", b = root_ / "same_b";
  ASSERT_EQ(run_cli("run " + data_.string() + " -o " + a.string()).exit_code, 0);
  ASSERT_EQ(run_cli("run " + data_.string() + " -o " + b.string()).exit_code, 0);
  for (const char* f : {"map.cd", "map.pgm", "detections.pgm", "sonar.sd", "map.png"}) {
    EXPECT_EQ(read_file(a / f).value(), read_file(b / f).value()) << f;
  }
  // And the simulator: same seed, same bytes.
  const fs::path d2 = root_ / "data_again";
  ASSERT_EQ(run_cli("simulate --scene corridor --frames 40 --seed 7 -o " + d2.string()).exit_code, 0);
  EXPECT_EQ(read_file(data_ / "left" / "000017.png").value(),
            read_file(d2 / "left" / "000017.png").value());
}

// summary.json's `settings` is a configuration: `run --config` on it reproduces the run byte for
// byte, for every preset (and on a rig whose D and ranges the default preset derives: KITTI's,
// in RealKitti below).
TEST_F(RunE2E, RecordedSettingsReproduceTheRunForEveryPreset) {
  for (const char* preset : {"default", "thesis-corridor", "thesis-lowlight", "thesis-open-area"}) {
    SCOPED_TRACE(preset);
    const fs::path a = root_ / (std::string("settings_") + preset);
    const fs::path b = root_ / (std::string("settings_again_") + preset);
    ASSERT_EQ(run_cli("run " + data_.string() + " -q --max-frames 15 --preset " + preset + " -o " +
                      a.string()).exit_code, 0);
    const auto summary = nlohmann::json::parse(read_file(a / "summary.json").value());
    const fs::path config = root_ / (std::string("settings_") + preset + ".json");
    std::ofstream(config) << summary["settings"].dump(2);
    const Result again = run_cli("run " + data_.string() + " -q --max-frames 15 --config " +
                                 config.string() + " -o " + b.string());
    ASSERT_EQ(again.exit_code, 0) << again.err;
    for (const char* f : {"map.cd", "map.pgm", "map.yaml", "detections.pgm", "sonar.sd", "map.png"}) {
      EXPECT_EQ(read_file(a / f).value(), read_file(b / f).value()) << f;
    }
    const auto summary_again = nlohmann::json::parse(read_file(b / "summary.json").value());
    EXPECT_EQ(summary_again["settings"], summary["settings"]);
  }
}

// The overlay replayed from map.cd alone (each frame's record cells as hits, its #free line as
// misses, by OccupancyGrid's rules and the recorded settings) is map.pgm, cell for cell: what
// the viewer's slider relies on (docs/viewer.md).
TEST_F(RunE2E, MapCdReplaysToMapPgm) {
  const fs::path out = root_ / "replay";
  ASSERT_EQ(run_cli("run " + data_.string() + " -o " + out.string() + " -q").exit_code, 0);
  const std::string text = read_file(out / "map.cd").value();
  auto cd = io::parse_plane_data(text, "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  std::vector<std::vector<mapping::CellIndex>> misses;
  for (std::size_t at = text.find("\n#free"); at != std::string::npos; at = text.find("\n#free", at + 1)) {
    const std::size_t eol = text.find('\n', at + 1);
    auto cells = io::parse_cd_free_line(std::string_view(text).substr(at + 1, eol - at - 1));
    ASSERT_TRUE(cells.has_value()) << cells.status().message();
    misses.push_back(std::move(*cells));
  }
  ASSERT_EQ(misses.size(), cd->frames.size());  // one line per frame
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  const auto& o = summary["settings"]["overlay"];
  EXPECT_GT(summary["free_line_bytes_per_frame"].get<double>(), 0);
  const mapping::GridGeometry g{cd->resolution_mm};
  auto grid = mapping::OccupancyGrid::create(
      g, {o["hit_probability"].get<double>(), o["miss_probability"].get<double>(),
          o["min_probability"].get<double>(), o["max_probability"].get<double>()});
  ASSERT_TRUE(grid.has_value());
  std::size_t miss_cells = 0;
  for (std::size_t k = 0; k < cd->frames.size(); ++k) {
    mapping::FrameCells cells;
    for (const io::CdObject& ob : cd->frames[k].objects) {
      for (const io::CdCell& c : ob.cells) {
        const mapping::CellIndex ci{c.x, c.y};
        if (std::find(cells.hits.begin(), cells.hits.end(), ci) == cells.hits.end()) {
          cells.hits.push_back(ci);
        }
      }
    }
    cells.misses = misses[k];
    miss_cells += cells.misses.size();
    grid->update(cells);
  }
  EXPECT_GT(miss_cells, 1000u);
  auto map = io::read_ros_map(out / "map.yaml");
  ASSERT_TRUE(map.has_value()) << map.status().message();
  const int x0 = static_cast<int>(std::lround(map->origin_x_m * 1000 / g.resolution_mm));
  const int y0 = static_cast<int>(std::lround(map->origin_y_m * 1000 / g.resolution_mm));
  const mapping::CellBox box{x0, y0, x0 + map->cells.width() - 1, y0 + map->cells.height() - 1};
  const io::RosMap replayed = io::occupancy_to_ros_map(*grid, box);
  int free = 0, occupied = 0;
  for (int y = 0; y < map->cells.height(); ++y) {
    for (int x = 0; x < map->cells.width(); ++x) {
      ASSERT_EQ(replayed.cells(x, y), map->cells(x, y)) << "cell " << x0 + x << ", " << y0 + y;
      free += map->cells(x, y) == io::kPgmFree;
      occupied += map->cells(x, y) == io::kPgmOccupied;
    }
  }
  EXPECT_GT(free, 100);
  EXPECT_GT(occupied, 10);
}

// The thesis's presets have no overlay: their map.cd is the records and nothing else, as before
// the #free lines existed.
TEST_F(RunE2E, ThesisPresetMapCdHasOnlyTheRecords) {
  const fs::path out = root_ / "thesis";
  ASSERT_EQ(run_cli("run " + data_.string() + " --preset thesis-corridor -o " + out.string() + " -q")
                .exit_code,
            0);
  const std::string text = read_file(out / "map.cd").value();
  auto cd = io::parse_plane_data(text, "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  ASSERT_EQ(cd->frames.size(), 40u);
  std::string expected = io::cd_header_line(cd->resolution_mm);
  for (const io::CdFrame& f : cd->frames) expected += io::format_cd_frame(f);
  EXPECT_EQ(text, expected);
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_FALSE(summary.contains("free_line_bytes_per_frame"));
  EXPECT_DOUBLE_EQ(summary["bytes_per_frame"].get<double>(),
                   static_cast<double>(text.size() - io::cd_header_line(cd->resolution_mm).size()) /
                       40.0);
}

TEST_F(RunE2E, InterruptedRunKeepsEveryFinishedFrame) {
  const fs::path out = root_ / "interrupted";
  const std::string cmd = std::string(STEREOMAP_CLI) + " run " + data_.string() + " -o " +
                          out.string() + " --realtime -q";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // 40 frames at 10 Hz take 4 s: stop it once a few frames are in map.cd (polling, so a slow
  // start on a loaded machine does not make the test flaky).
  wait_for_frames(out / "map.cd", 4);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_GT(cd->frames.size(), 3u);
  EXPECT_LT(cd->frames.size(), 40u);
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_EQ(summary["frames"].get<std::size_t>(), cd->frames.size());
  EXPECT_TRUE(io::read_ros_map(out / "map.yaml").has_value());
}

TEST_F(RunE2E, KilledRunStillHasAReadableCdAndAMap) {
  const fs::path out = root_ / "killed";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = std::string("exec ") + STEREOMAP_CLI + " run " + data_.string() +
                            " -o " + out.string() + " --realtime -q --config " +
                            (root_ / "checkpoint.yaml").string();
    std::ofstream(root_ / "checkpoint.yaml") << "checkpoint_every_frames: 5\n";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  wait_for_frames(out / "map.cd", 12);
  kill(pid, SIGKILL);  // no chance to clean up
  int status = 0;
  waitpid(pid, &status, 0);
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_GE(cd->frames.size(), 5u);
  // The last checkpoint's map is whole (written to a temporary file and renamed).
  EXPECT_TRUE(io::read_ros_map(out / "map.yaml").has_value());
}

TEST_F(RunE2E, BadFramesAreSkippedOrStopTheRunWithStrict) {
  const fs::path broken = root_ / "broken";
  fs::copy(data_, broken, fs::copy_options::recursive);
  std::ofstream(broken / "right" / "000010.png", std::ios::trunc) << "not a png";
  const fs::path out = root_ / "skipped";
  Result r = run_cli("run " + broken.string() + " -o " + out.string() + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped frame 10:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("000010.png"), std::string::npos) << r.err;
  EXPECT_EQ(io::read_plane_data(out / "map.cd")->frames.size(), 39u);

  const fs::path strict = root_ / "strict";
  Result s = run_cli("run " + broken.string() + " -o " + strict.string() + " -q --strict");
  EXPECT_EQ(s.exit_code, 2);
  EXPECT_NE(s.err.find("frame 10:"), std::string::npos) << s.err;
  EXPECT_EQ(std::count(s.err.begin(), s.err.end(), '\n'), 1) << s.err;
  // Everything before the bad frame is kept.
  EXPECT_EQ(io::read_plane_data(strict / "map.cd")->frames.size(), 10u);
  EXPECT_TRUE(io::read_ros_map(strict / "map.yaml").has_value());
}

TEST_F(RunE2E, AFifoInPlaceOfAFrameIsABadFrameNotAHang) {
  const fs::path fifo_set = root_ / "fifo";
  fs::copy(data_, fifo_set, fs::copy_options::recursive);
  const fs::path frame = fifo_set / "right" / "000010.png";
  fs::remove(frame);
  ASSERT_EQ(::mkfifo(frame.c_str(), 0600), 0);
  // `timeout` bounds the test itself: before the fix the run blocked for ever on the open.
  const fs::path out = root_ / "fifo_skipped";
  Result r = run_cli("run " + fifo_set.string() + " -o " + out.string() + " -q", 60);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("skipped frame 10: " + frame.string() + ": not a regular file (a FIFO)"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(io::read_plane_data(out / "map.cd")->frames.size(), 39u);

  const fs::path strict = root_ / "fifo_strict";
  Result s = run_cli("run " + fifo_set.string() + " -o " + strict.string() + " -q --strict", 60);
  EXPECT_EQ(s.exit_code, 2) << s.err;
  EXPECT_NE(s.err.find("not a regular file (a FIFO)"), std::string::npos) << s.err;
  EXPECT_EQ(std::count(s.err.begin(), s.err.end(), '\n'), 1) << s.err;
  EXPECT_EQ(io::read_plane_data(strict / "map.cd")->frames.size(), 10u);
  EXPECT_TRUE(io::read_ros_map(strict / "map.yaml").has_value());
}

// Starts `run` on `dataset` with --realtime, waits for `frames` frames in map.cd, sends `sig`
// and returns how long the run took to exit after it, in ms; `status` gets the wait status.
double stop_mid_run(const fs::path& dataset, const fs::path& out, int sig, std::size_t frames,
                    int& status) {
  pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = std::string("exec ") + STEREOMAP_CLI + " run " + dataset.string() +
                            " -o " + out.string() + " --realtime -q";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  wait_for_frames(out / "map.cd", frames);
  // Time for the next frame to be read and to reach its pacing wait (the data set's clock makes
  // that wait 1000 s, so no further frame can finish meanwhile): on a loaded machine the signal
  // could otherwise come while the frame was still being read, and the run rightly map one less.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto sent = std::chrono::steady_clock::now();
  kill(pid, sig);
  // Bounded: a run that ignores the signal is killed after 10 s and fails the test.
  pid_t done = 0;
  while ((done = waitpid(pid, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() - sent < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count();
  if (done == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  return ms;
}

TEST_F(RunE2E, SigtermEndsARunWithinASecondWithEveryFinishedFrame) {
  // A data set whose clock jumps 1000 s after frame 5: --realtime then waits that long for
  // frame 6, the wait a stop must cut short (as it must a read from a hung mount).
  const fs::path paused = root_ / "paused";
  fs::copy(data_, paused, fs::copy_options::recursive);
  {
    std::istringstream in(read_file(paused / "poses.csv").value());
    std::ostringstream outcsv;
    std::string line;
    for (int n = 0; std::getline(in, line); ++n) {
      if (n > 6) {  // line 0 is the header; frame k is line k + 1
        const auto c1 = line.find(',');
        const auto c2 = line.find(',', c1 + 1);
        const double t = std::stod(line.substr(c1 + 1, c2 - c1 - 1)) + 1000.0;
        line = line.substr(0, c1 + 1) + std::to_string(t) + line.substr(c2);
      }
      outcsv << line << "\n";
    }
    ASSERT_TRUE(write_file_atomically(paused / "poses.csv", outcsv.str()));
  }
  for (const int sig : {SIGTERM, SIGINT}) {
    SCOPED_TRACE(sig == SIGTERM ? "SIGTERM" : "SIGINT");
    const fs::path out = root_ / ("paused_out_" + std::to_string(sig));
    int status = 0;
    const double ms = stop_mid_run(paused, out, sig, 6, status);
    std::cerr << "run ended " << ms << " ms after signal " << sig << "\n";
    EXPECT_LT(ms, 1000.0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    auto cd = io::read_plane_data(out / "map.cd");
    ASSERT_TRUE(cd.has_value()) << cd.status().message();
    // Frames 0..5, and frame 6: read, and in hand when the stop cut its pacing wait short.
    EXPECT_EQ(cd->frames.size(), 7u);
    EXPECT_FALSE(cd->truncated);
    auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
    EXPECT_TRUE(summary["interrupted"].get<bool>());
    EXPECT_EQ(summary["frames"].get<std::size_t>(), 7u);
    EXPECT_TRUE(io::read_ros_map(out / "map.yaml").has_value());
  }
}

void expect_one_line_error(const std::string& args, const std::string& needle) {
  Result r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args;
  EXPECT_NE(r.err.find(needle), std::string::npos) << args << " -> " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(RunE2E, InputErrorsAreOneLineAndExitTwo) {
  const std::string out = " -o " + (root_ / "unused").string();
  expect_one_line_error("run /nonexistent/data" + out, "/nonexistent/data: no such file");
  expect_one_line_error("run " + root_.string() + out, "neither a stereomap data set");
  std::ofstream(root_ / "bad.yaml") << "matcher: {max_disparty: 3}\n";
  expect_one_line_error("run " + data_.string() + out + " --config " + (root_ / "bad.yaml").string(),
                        "matcher.max_disparty: unknown key");
  expect_one_line_error("run " + data_.string() + out + " --preset fastest",
                        "--preset: fastest not in {default,thesis-corridor,");
  expect_one_line_error("run " + data_.string() + out + " --max-disparity 400",
                        "matcher.max_disparity = 400");
  // A pair without a calibration, and a calibration for another size.
  const std::string l = (data_ / "left" / "000000.png").string();
  const std::string rr = (data_ / "right" / "000000.png").string();
  expect_one_line_error("run " + l + " " + rr + out, "no calibration");
  const fs::path small = root_ / "small.png";
  cv::imwrite(small.string(), cv::Mat(100, 100, CV_8UC1, cv::Scalar(1)));
  expect_one_line_error("run " + l + " " + small.string() + out + " --calib " +
                            (data_ / "calib.yaml").string(),
                        "differs");
  // A truncated poses.csv line is dropped with a note; a NaN pose is an error naming the line.
  const fs::path nan = root_ / "nan";
  fs::copy(data_, nan, fs::copy_options::recursive);
  {
    std::string poses = read_file(nan / "poses.csv").value();
    const auto begin = poses.find("\n3,") + 1;
    const auto end = poses.find('\n', begin);
    poses.replace(begin, end - begin, "3,0.3000,nan,0.000,90.0000,0.000,0.000,90.0000");
    std::ofstream(nan / "poses.csv", std::ios::trunc) << poses;
  }
  expect_one_line_error("run " + nan.string() + out, "poses.csv:5");
  // A video whose header FFmpeg cannot parse: FFmpeg logged "[avi @ 0x…] Something went wrong
  // during header parsing, …" on stderr before our line (issue 16).
  {
    std::string avi = "RIFF";
    avi += std::string(4, '\0') + "AVI LIST";
    for (int k = 0; k < 3000; ++k) avi += static_cast<char>((k * 7919 + 13) % 251);
    std::ofstream(root_ / "bad.avi", std::ios::binary) << avi;
  }
  expect_one_line_error("run " + (root_ / "bad.avi").string() + out + " --calib " +
                            (data_ / "calib.yaml").string(),
                        "bad.avi: cannot open as video");
  // No output was written for any of these.
  EXPECT_FALSE(fs::exists(root_ / "unused" / "map.cd"));
}

// `--save-thumbnails` (issue 20): the left image and the disparity of each frame, named by its
// number in map.cd, and summary.json saying so; `=N` keeps every Nth.
TEST_F(RunE2E, SaveThumbnailsWritesEachFramesPairAndSummaryNamesThem) {
  const fs::path out = root_ / "thumbs";
  Result r = run_cli("run " + data_.string() + " -o " + out.string() + " --save-thumbnails -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  long long bytes = 0;
  int files = 0;
  for (const auto& e : fs::directory_iterator(out / "thumbs")) {
    bytes += static_cast<long long>(fs::file_size(e.path()));
    ++files;
  }
  EXPECT_EQ(files, 80);
  const cv::Mat input = cv::imread((data_ / "left" / "000039.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat left = cv::imread((out / "thumbs" / "000039-left.jpg").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat disparity =
      cv::imread((out / "thumbs" / "000039-disparity.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(left.empty());
  EXPECT_EQ(left.cols, std::min(input.cols, 320));
  EXPECT_EQ(left.type(), CV_8UC1);
  EXPECT_EQ(disparity.size(), left.size());
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["settings"]["thumbnails_every_frames"], 1);
  const auto& t = summary["thumbnails"];
  EXPECT_EQ(t["every_frames"], 1);
  EXPECT_EQ(t["frames"], 40);
  EXPECT_EQ(t["bytes"], bytes);
  EXPECT_EQ(t["left"], "thumbs/%06ld-left.jpg");
  EXPECT_EQ(t["disparity"], "thumbs/%06ld-disparity.png");

  const fs::path sparse = root_ / "thumbs_every_10";
  ASSERT_EQ(run_cli("run " + data_.string() + " -o " + sparse.string() + " --save-thumbnails=10 -q")
                .exit_code,
            0);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(sparse / "thumbs")) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{
                       "000000-disparity.png", "000000-left.jpg", "000010-disparity.png",
                       "000010-left.jpg", "000020-disparity.png", "000020-left.jpg",
                       "000030-disparity.png", "000030-left.jpg"}));
  EXPECT_EQ(nlohmann::json::parse(read_file(sparse / "summary.json").value())["thumbnails"]["frames"], 4);
}

TEST_F(RunE2E, AThumbnailThatCannotBeWrittenStopsTheRunKeepingEverythingBefore) {
  // OUTDIR/thumbs cannot be made: one line naming it, before any frame.
  const fs::path blocked = root_ / "thumbs_blocked";
  fs::create_directories(blocked);
  std::ofstream(blocked / "thumbs") << "a file where the folder goes";
  expect_one_line_error("run " + data_.string() + " -o " + blocked.string() + " --save-thumbnails -q",
                        (blocked / "thumbs").string() + ": cannot create the thumbnails' folder");
  // Frame 5's file cannot be written (a folder has its name): the run stops there, with frames
  // 0..5 in map.cd, the maps and summary.json written, and frames 0..4's thumbnails kept.
  const fs::path out = root_ / "thumbs_fail";
  fs::create_directories(out / "thumbs" / "000005-left.jpg" / "x");
  expect_one_line_error("run " + data_.string() + " -o " + out.string() + " --save-thumbnails -q",
                        (out / "thumbs" / "000005-left.jpg").string() +
                            ": cannot rename temporary file: Is a directory");
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_EQ(cd->frames.size(), 6u);
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["frames"], 6);
  EXPECT_EQ(summary["thumbnails"]["frames"], 5);
  EXPECT_TRUE(io::read_ros_map(out / "map.yaml").has_value());
  for (int f = 0; f < 5; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d-left.jpg", f);
    EXPECT_FALSE(cv::imread((out / "thumbs" / name).string()).empty()) << name;
  }
}

TEST_F(RunE2E, StereoPairWithCalibration) {
  const fs::path out = root_ / "pair";
  Result r = run_cli("run " + (data_ / "left" / "000005.png").string() + " " +
                     (data_ / "right" / "000005.png").string() + " --calib " +
                     (data_ / "calib.yaml").string() + " -o " + out.string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(io::read_plane_data(out / "map.cd")->frames.size(), 1u);
}

TEST_F(RunE2E, KittiLayoutWrittenByTheTest) {
  // The simulated frames in the KITTI odometry layout: calib.txt in metres, poses as 3x4.
  const fs::path k = root_ / "kitti";
  fs::create_directories(k / "image_0");
  fs::create_directories(k / "image_1");
  for (int i = 0; i < 5; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", i);
    fs::copy_file(data_ / "left" / name, k / "image_0" / name);
    fs::copy_file(data_ / "right" / name, k / "image_1" / name);
  }
  std::ofstream(k / "calib.txt") << "P0: 250 0 159.5 0 0 250 119.5 0 0 0 1 0\n"
                                 << "P1: 250 0 159.5 -22.5 0 250 119.5 0 0 0 1 0\n";
  std::ofstream poses(k / "poses.txt");
  for (int i = 0; i < 5; ++i) poses << "1 0 0 0 0 1 0 0 0 0 1 " << 0.03 * i << "\n";
  poses.close();
  std::ofstream(root_ / "kitti.yaml") << "mount: {height_mm: 470}\n";
  const fs::path out = root_ / "kitti_run";
  Result r = run_cli("run " + k.string() + " -o " + out.string() + " -q --config " +
                     (root_ / "kitti.yaml").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value());
  ASSERT_EQ(cd->frames.size(), 5u);
  // The robot moved 0.12 m forward along world x (KITTI's camera z).
  EXPECT_EQ(cd->frames.back().robot_x, 1);
  auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_DOUBLE_EQ(summary["rig"]["baseline_mm"].get<double>(), 90.0);
  EXPECT_FALSE(summary["settings"].contains("camera"));  // the input's own, not a config's
}

}  // namespace
}  // namespace stereomap

namespace stereomap {
namespace {

// Five real KITTI frames (tests/data/kitti-excerpt, 1226×370, fx·B ≈ 380 000 px·mm) with the
// `default` preset and nothing else: the rig window must derive a D and a range that map the
// street. Measured (docs/results.md, "A real street"): 154 occupied cells, none within 1.5 m of
// the driven path, 40 left and 113 right of it beyond 1.5 m.
TEST(RealKitti, DefaultMapsTheStreetOnBothSidesAndNothingOnTheRoad) {
  const fs::path out = fs::temp_directory_path() / ("stereomap_kitti_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const Result r = run_cli("run " + std::string(STEREOMAP_TEST_KITTI) + " -o " + out.string() + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json").value());
  EXPECT_EQ(summary["frames"], 5);
  EXPECT_EQ(summary["settings"]["matcher"]["max_disparity"], 127);
  EXPECT_EQ(summary["derived"].size(), 3u);
  // Read back, the settings map the same street: D and the ranges now given explicitly.
  const fs::path config = out.string() + "-settings.json";
  std::ofstream(config) << summary["settings"].dump();
  const fs::path again = out.string() + "-again";
  fs::remove_all(again);
  const Result r2 = run_cli("run " + std::string(STEREOMAP_TEST_KITTI) + " -o " + again.string() +
                            " -q --config " + config.string());
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  for (const char* f : {"map.cd", "map.pgm", "detections.pgm"}) {
    EXPECT_EQ(read_file(out / f).value(), read_file(again / f).value()) << f;
  }
  fs::remove_all(again);
  fs::remove(config);
  auto map = io::read_ros_map(out / "map.yaml");
  ASSERT_TRUE(map.has_value()) << map.status().message();
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value());
  ASSERT_EQ(cd->frames.size(), 5u);
  // The driven path: the robot's cells, joined by straight lines (x forward).
  std::vector<std::pair<int, int>> path;
  for (const io::CdFrame& f : cd->frames) path.emplace_back(f.robot_x, f.robot_y);
  ASSERT_GT(path.back().first - path.front().first, 400);  // more than 40 m driven
  auto path_y = [&](int x) {
    for (std::size_t i = 1; i < path.size(); ++i) {
      const auto [x0, y0] = path[i - 1];
      const auto [x1, y1] = path[i];
      if (x >= x0 && x <= x1) return y0 + (y1 - y0) * double(x - x0) / std::max(1, x1 - x0);
    }
    return double(path.back().second);
  };
  const double res_mm = map->resolution_m * 1000;
  const int ox = static_cast<int>(std::lround(map->origin_x_m * 1000 / res_mm));
  const int oy = static_cast<int>(std::lround(map->origin_y_m * 1000 / res_mm));
  int occupied = 0, on_road = 0, left = 0, right = 0;
  for (int y = 0; y < map->cells.height(); ++y) {
    for (int x = 0; x < map->cells.width(); ++x) {
      if (map->cells(x, y) != io::kPgmOccupied) continue;
      ++occupied;
      const int cx = ox + x, cy = oy + y;
      const double lateral = cy - path_y(cx);
      if (cx >= path.front().first && cx <= path.back().first && std::abs(lateral) <= 15) ++on_road;
      if (lateral > 15) ++left;
      if (lateral < -15) ++right;
    }
  }
  EXPECT_GE(occupied, 100);
  EXPECT_EQ(on_road, 0);
  EXPECT_GE(left, 25);
  EXPECT_GE(right, 70);
  fs::remove_all(out);
}

// A full disk, made with the file size limit (RLIMIT_FSIZE, 1 KiB; SIGXFSZ ignored so that the
// write fails with EFBIG as on a full disk): map.cd fills first, and the one line names it; the
// frames written before it are in map.cd, readable. (Issue 16's probe saw the message name
// map.png while map.cd had run out first.)
TEST(RealKitti, AFullDiskIsReportedByTheFileThatFilledIt) {
  const fs::path out = fs::temp_directory_path() / ("stereomap_full_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string err = (out.string() + ".err");
  const std::string cmd = "trap '' XFSZ; ulimit -f 1; exec " + std::string(STEREOMAP_CLI) +
                          " run " + std::string(STEREOMAP_TEST_KITTI) + " -o " + out.string() +
                          " -q 2>" + err;
  const int status = std::system(("sh -c \"" + cmd + "\"").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string text = read_file(err).value();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(text.rfind("stereomap run: " + (out / "map.cd").string() + ": write failed: File too large", 0), 0u)
      << text;
  auto cd = io::read_plane_data(out / "map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_GE(cd->frames.size(), 1u);
  EXPECT_LE(fs::file_size(out / "map.cd"), 1024u);
  fs::remove_all(out);
  fs::remove(err);
}

}  // namespace
}  // namespace stereomap
