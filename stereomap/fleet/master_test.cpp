#include "stereomap/fleet/master.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "stereomap/io/ros_map.h"
#include "stereomap/io/test_dir.h"

namespace stereomap::fleet {
namespace {

namespace fs = std::filesystem;

class FleetMapTest : public io::testing::TempDirTest {
 protected:
  FleetMapTest() : TempDirTest("stereomap_fleet_map_") {}

  FleetMap open(std::size_t max_payload_bytes = kMaxPayloadBytes) {
    FleetMapOptions o;
    o.outdir = dir_;
    o.max_payload_bytes = max_payload_bytes;
    o.on_note = [this](const std::string& s) { notes_.push_back(s); };
    auto m = FleetMap::open(o);
    EXPECT_TRUE(m.has_value()) << m.status().message();
    return std::move(*m);
  }

  // Frame k of a robot: one object of k+1 cells in a row at y = k.
  static io::CdFrame frame(int k) {
    io::CdFrame f;
    f.robot_x = k;
    f.robot_theta_deg = 90;
    io::CdObject o;
    o.distance_mm = 1000 + k;
    for (int i = 0; i <= k; ++i) o.cells.push_back({i, k, 0.75});
    f.objects.push_back(o);
    return f;
  }
  static std::string payload(std::int64_t seq, int k) {
    FrameMessage m;
    m.seq = seq;
    m.frame = frame(k);
    return encode_frame(m);
  }
  static std::string info(const std::string& id, Pose2D pose = {}) {
    RobotInfo i;
    i.robot_id = id;
    i.fleet_pose = pose;
    return encode_info(i);
  }
  // What the robot's own map.cd holds for frames 0..n-1.
  static std::string robot_cd(int n) {
    std::string s = io::cd_header_line(100);
    for (int k = 0; k < n; ++k) s += io::format_cd_frame(frame(k));
    return s;
  }
  void send(FleetMap& m, const std::string& topic, const std::string& p) {
    ASSERT_TRUE(m.on_message(topic, p, now_us()));
  }
  static std::set<std::pair<int, int>> occupied(const fs::path& yaml) {
    auto map = io::read_ros_map(yaml);
    EXPECT_TRUE(map.has_value()) << map.status().message();
    std::set<std::pair<int, int>> cells;
    const int ox = static_cast<int>(std::lround(map->origin_x_m * 10));
    const int oy = static_cast<int>(std::lround(map->origin_y_m * 10));
    for (int y = 0; y < map->cells.height(); ++y)
      for (int x = 0; x < map->cells.width(); ++x)
        if (map->cells(x, y) == io::kPgmOccupied) cells.insert({ox + x, oy + y});
    return cells;
  }

  std::vector<std::string> notes_;
};

TEST_F(FleetMapTest, FramesInOrderMakeTheRobotsOwnMapCd) {
  FleetMap m = open();
  send(m, "stereomap/robots/r1/info", info("r1"));
  for (int k = 0; k < 5; ++k) send(m, "stereomap/robots/r1/frames", payload(k, k));
  ASSERT_TRUE(m.close());
  EXPECT_EQ(slurp(dir_ / "robots/r1/map.cd"), robot_cd(5));
  EXPECT_TRUE(fs::exists(dir_ / "robots/r1/info.json"));
  EXPECT_FALSE(fs::exists(dir_ / "robots/r1/gaps.csv"));
  // Frame k hit cells (0..k, k): 15 cells in all.
  EXPECT_EQ(occupied(dir_ / "map.yaml").size(), 15u);
  EXPECT_EQ(occupied(dir_ / "detections.yaml").size(), 15u);
  EXPECT_TRUE(fs::exists(dir_ / "map.png"));
}

TEST_F(FleetMapTest, DuplicatesAreDroppedAndGapsRecorded) {
  FleetMap m = open();
  send(m, "stereomap/robots/r1/info", info("r1"));
  for (int seq : {0, 1, 1, 0, 2, 5, 6, 3, 6, 7}) send(m, "stereomap/robots/r1/frames", payload(seq, seq));
  ASSERT_TRUE(m.close());
  const RobotRecord& r = m.robots().at("r1");
  EXPECT_EQ(r.frames, 6);        // 0 1 2 5 6 7
  EXPECT_EQ(r.duplicates, 4);    // 1 0 3 (inside the gap, late) 6
  EXPECT_EQ(r.missing, 2);       // 3 4
  EXPECT_EQ(r.gaps, 1);
  EXPECT_EQ(slurp(dir_ / "robots/r1/gaps.csv"), "3,4\n");
  auto cd = io::read_plane_data(dir_ / "robots/r1/map.cd");
  ASSERT_EQ(cd->frames.size(), 6u);
  EXPECT_EQ(cd->frames[3], frame(5));
  ASSERT_FALSE(notes_.empty());
  EXPECT_NE(std::find(notes_.begin(), notes_.end(), "robot r1: frames 3..4 missing (gaps.csv)"),
            notes_.end());
}

TEST_F(FleetMapTest, MalformedMessagesAreCountedAndDroppedNotFatal) {
  FleetMap m = open();
  send(m, "stereomap/robots/r1/frames", "garbage");
  send(m, "stereomap/robots/r1/frames", "stereomap-frame 1 seq=0 resolution_mm=50\n1 2 3 -1 -1\n\n");
  send(m, "stereomap/robots/r1/info", "{not json");
  send(m, "stereomap/robots/r1/info", info("r2"));  // another robot's description
  send(m, "stereomap/robots/a+b/frames", payload(0, 0));
  send(m, "stereomap/robots/r1/frames", std::string("\0\xff\n", 3));
  send(m, "stereomap/robots/r1/frames", payload(0, 0));
  EXPECT_EQ(m.malformed(), 6);
  EXPECT_EQ(m.frames(), 1);
  ASSERT_TRUE(m.checkpoint());
  const std::string json = slurp(dir_ / "master.json");
  EXPECT_NE(json.find("\"malformed\": 6"), std::string::npos) << json;
  EXPECT_NE(std::find_if(notes_.begin(), notes_.end(),
                         [](const std::string& n) {
                           return n == "stereomap/robots/r1/frames: not a stereomap frame (no "
                                       "'stereomap-frame 1' first line) (dropped)";
                         }),
            notes_.end());
}

TEST_F(FleetMapTest, PayloadsOverTheLimitAreMalformedAndNotedAFewTimes) {
  FleetMap m = open();
  // A frame that parses but is over 1 MiB: 80 000 cells of "i 0 1.0000;".
  FrameMessage big;
  io::CdObject o;
  o.distance_mm = 1000;
  for (int i = 0; i < 80000; ++i) o.cells.push_back({i, 0, 1.0});
  big.frame.objects.push_back(o);
  const std::string p = encode_frame(big);
  ASSERT_GT(p.size(), kMaxPayloadBytes);
  ASSERT_TRUE(decode_frame(p, "big").has_value());  // refused for its size alone
  for (int k = 0; k < 25; ++k) send(m, "stereomap/robots/r1/frames", p);
  send(m, "stereomap/robots/r1/info", std::string(kMaxPayloadBytes + 1, '{'));
  EXPECT_EQ(m.malformed(), 26);
  EXPECT_EQ(m.frames(), 0);
  // The notes stop at 20, the last saying so; each names the topic and the sizes.
  ASSERT_EQ(notes_.size(), 20u);
  EXPECT_EQ(notes_[0], "stereomap/robots/r1/frames: a payload of " + std::to_string(p.size()) +
                           " bytes is over the limit of 1048576 (dropped)");
  EXPECT_NE(notes_.back().find("further drops are only counted"), std::string::npos);
  // The robot's next frame of a normal size is taken as frame 0.
  send(m, "stereomap/robots/r1/frames", payload(0, 0));
  EXPECT_EQ(m.frames(), 1);
}

TEST_F(FleetMapTest, APayloadOfExactlyTheLimitIsTaken) {
  const std::string p0 = payload(0, 3);
  FleetMap m = open(p0.size());
  send(m, "stereomap/robots/r1/frames", p0);
  send(m, "stereomap/robots/r1/frames", payload(1, 4));  // one cell more: over the limit
  EXPECT_EQ(m.frames(), 1);
  EXPECT_EQ(m.malformed(), 1);
}

TEST_F(FleetMapTest, TheLimitIsValidated) {
  FleetMapOptions o;
  o.outdir = dir_;
  o.max_payload_bytes = 0;
  auto m = FleetMap::open(o);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.status().message(), "max_payload_bytes = 0: must be in [1, 268435456]");
}

TEST_F(FleetMapTest, FramesBeforeTheInfoArePlacedWhenItComes) {
  FleetMap m = open();
  send(m, "stereomap/robots/r1/frames", payload(0, 0));
  send(m, "stereomap/robots/r1/frames", payload(1, 1));
  ASSERT_TRUE(m.checkpoint());
  EXPECT_FALSE(fs::exists(dir_ / "map.yaml"));  // nothing placed yet
  send(m, "stereomap/robots/r1/info", info("r1", {1000, 0, 0}));
  ASSERT_TRUE(m.close());
  // (0,0), (0,1), (1,1) shifted by 10 cells in x.
  EXPECT_EQ(occupied(dir_ / "map.yaml"),
            (std::set<std::pair<int, int>>{{10, 0}, {10, 1}, {11, 1}}));
}

TEST_F(FleetMapTest, TwoRobotsInTheFleetFrame) {
  FleetMap m = open();
  send(m, "stereomap/robots/a/info", info("a"));
  send(m, "stereomap/robots/b/info", info("b", {0, 0, deg_to_rad(90)}));
  send(m, "stereomap/robots/a/frames", payload(0, 1));  // cells (0,1), (1,1)
  send(m, "stereomap/robots/b/frames", payload(0, 1));  // turned a quarter: (-2,0), (-2,1)
  ASSERT_TRUE(m.close());
  EXPECT_EQ(occupied(dir_ / "map.yaml"),
            (std::set<std::pair<int, int>>{{0, 1}, {1, 1}, {-2, 0}, {-2, 1}}));
}

TEST_F(FleetMapTest, ARestartGoesOnWhereTheLastMasterStopped) {
  {
    FleetMap m = open();
    send(m, "stereomap/robots/r1/info", info("r1"));
    for (int seq : {0, 1, 2, 4}) send(m, "stereomap/robots/r1/frames", payload(seq, seq));
    ASSERT_TRUE(m.checkpoint());
    // No close(): a kill leaves the files as they are.
  }
  // And a kill inside a write leaves a torn record at the end of map.cd.
  std::ofstream(dir_ / "robots/r1/map.cd", std::ios::app) << "9 9 90 1 10";
  FleetMap m = open();
  const RobotRecord& r = m.robots().at("r1");
  EXPECT_EQ(r.frames, 4);
  EXPECT_EQ(r.next_seq, 5);  // 4 frames written + frame 3 in the gap
  for (int seq : {3, 4, 5, 6}) send(m, "stereomap/robots/r1/frames", payload(seq, seq));
  ASSERT_TRUE(m.close());
  EXPECT_EQ(m.robots().at("r1").duplicates, 2);
  auto cd = io::read_plane_data(dir_ / "robots/r1/map.cd");
  ASSERT_TRUE(cd.has_value()) << cd.status().message();
  EXPECT_FALSE(cd->truncated);
  ASSERT_EQ(cd->frames.size(), 6u);
  EXPECT_EQ(cd->frames[4], frame(5));
  // The map holds the frames read back and the new ones: frames 0 1 2 4 5 6.
  EXPECT_EQ(occupied(dir_ / "map.yaml").size(), 1u + 2 + 3 + 5 + 6 + 7);
}

// gaps.csv is appended to after a restart, so a line torn by the kill went on with the next gap
// ("5," then "7,9\n": "5,7,9"); the torn line is dropped first, and the file reads back whole.
TEST_F(FleetMapTest, ATornGapsLineIsDroppedBeforeTheNextGapIsAppended) {
  {
    FleetMap m = open();
    send(m, "stereomap/robots/r1/info", info("r1"));
    for (int seq : {0, 1, 2, 4}) send(m, "stereomap/robots/r1/frames", payload(seq, seq));
    ASSERT_TRUE(m.checkpoint());
  }
  const fs::path gaps = dir_ / "robots/r1/gaps.csv";
  std::ofstream(gaps, std::ios::app) << "5,";
  {
    FleetMap m = open();
    EXPECT_EQ(m.robots().at("r1").next_seq, 5);
    EXPECT_EQ(slurp(gaps), "3,3\n");
    EXPECT_NE(std::find(notes_.begin(), notes_.end(),
                        gaps.string() + ":2: last line is cut short; dropped"),
              notes_.end());
    send(m, "stereomap/robots/r1/frames", payload(7, 7));
    ASSERT_TRUE(m.close());
  }
  EXPECT_EQ(slurp(gaps), "3,3\n5,6\n");
  FleetMap m = open();
  EXPECT_EQ(m.robots().at("r1").missing, 3);
  EXPECT_EQ(m.robots().at("r1").next_seq, 8);
}

// gaps.csv by the CSV rules: a bad line names the file, the line and the column.
TEST_F(FleetMapTest, ABadGapsLineIsAnErrorNamingItsLine) {
  {
    FleetMap m = open();
    send(m, "stereomap/robots/r1/info", info("r1"));
    send(m, "stereomap/robots/r1/frames", payload(0, 0));
    ASSERT_TRUE(m.close());
  }
  const fs::path gaps = dir_ / "robots/r1/gaps.csv";
  FleetMapOptions o;
  o.outdir = dir_;
  for (auto [text, message] : std::vector<std::pair<std::string, std::string>>{
           {"3,4\n6,5\n", ":2: last = \"5\": must be a sequence number >= first"},
           {"3,4x\n", ":1: last = \"4x\": must be a sequence number >= first"},
           {"-1,4\n", ":1: first = \"-1\": must be a sequence number >= 0"},
           {"3,4,5\n", ":1: has 3 fields, expected 2 (first,last)"},
           {"0,9223372036854775806\n1,9223372036854775806\n",
            ":2: the gaps add up to more frames than a long counts"}}) {
    std::ofstream(gaps, std::ios::trunc) << text;
    auto m = FleetMap::open(o);
    ASSERT_FALSE(m.has_value()) << text;
    EXPECT_EQ(m.status().message(), gaps.string() + message);
  }
}

}  // namespace
}  // namespace stereomap::fleet
