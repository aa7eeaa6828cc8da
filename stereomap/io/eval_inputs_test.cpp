#include "stereomap/io/eval_inputs.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;
using mapping::CellState;

fs::path fresh_dir(const std::string& name) {
  // The pid keeps concurrent runs (two build folders) apart.
  const fs::path dir =
      fs::temp_directory_path() / ("stereomap_eval_inputs_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

RosMap ros(int w, int h, double ox_m, double oy_m, std::uint8_t fill = kPgmUnknown) {
  RosMap m;
  m.cells = Image<std::uint8_t>(w, h, fill);
  m.resolution_m = 0.1;
  m.origin_x_m = ox_m;
  m.origin_y_m = oy_m;
  return m;
}

TEST(EvalInputs, PixelsAreReadAsMapServerDoes) {
  RosMap m = ros(6, 1, -0.3, 0.2);
  // p = (255 − v)/255 against 0.65 and 0.196: 50 → 0.80 occupied, 100 → 0.61 unknown,
  // 205 → 0.196 unknown (not below), 210 → 0.18 free.
  const std::uint8_t v[6] = {kPgmOccupied, 50, 100, kPgmUnknown, 210, kPgmFree};
  for (int x = 0; x < 6; ++x) m.cells(x, 0) = v[x];
  auto c = to_cell_map(m, "m.yaml");
  ASSERT_TRUE(c) << c.status().message();
  EXPECT_EQ(c->origin, (mapping::CellIndex{-3, 2}));
  EXPECT_DOUBLE_EQ(c->resolution_mm, 100);
  const CellState want[6] = {CellState::kOccupied, CellState::kOccupied, CellState::kUnknown,
                             CellState::kUnknown,  CellState::kFree,     CellState::kFree};
  for (int x = 0; x < 6; ++x) EXPECT_EQ(c->cells(x, 0), want[x]) << x;
  // Another threshold in the YAML changes the reading.
  m.occupied_thresh = 0.9;
  EXPECT_EQ(to_cell_map(m, "m.yaml")->cells(1, 0), CellState::kUnknown);
}

TEST(EvalInputs, OriginOffTheCellGridIsAnError) {
  auto c = to_cell_map(ros(2, 2, 0.05, 0), "D/gt/map.yaml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.status().message().rfind("D/gt/map.yaml: origin [0.05, 0]", 0), 0u)
      << c.status().message();
}

TEST(EvalInputs, FilesWithDifferentOriginsAlignAfterReading) {
  // A wall of 3 cells at world cells (2..4, 5) in a truth whose origin is (-1, 3), and a run
  // whose map starts at (3, 5): its first two cells are the wall's last two. Written and read
  // back, so the PGM's top-row-first order is part of the test.
  const fs::path dir = fresh_dir("align");
  RosMap truth = ros(8, 4, -0.1, 0.3, kPgmFree);
  for (int i = 2; i <= 4; ++i) truth.cells(i + 1, 5 - 3) = kPgmOccupied;
  RosMap run = ros(3, 1, 0.3, 0.5);
  run.cells(0, 0) = run.cells(1, 0) = kPgmOccupied;
  ASSERT_TRUE(write_ros_map(dir / "truth", truth));
  ASSERT_TRUE(write_ros_map(dir / "run", run));
  auto t = read_cell_map(dir / "truth.yaml");
  auto r = read_cell_map(dir / "run.yaml");
  ASSERT_TRUE(t && r);
  mapping::GroundTruthMaps gt{*t, *t, {}};
  auto s = mapping::evaluate_map(*r, gt);
  ASSERT_TRUE(s) << s.status().message();
  EXPECT_EQ(s->detected_cells, 2);
  EXPECT_DOUBLE_EQ(s->exact.precision, 1.0);
  EXPECT_DOUBLE_EQ(s->exact.recall, 2.0 / 3.0);
  fs::remove_all(dir);
}

TEST(EvalInputs, DoorwaysCsv) {
  const fs::path dir = fresh_dir("doors");
  std::ofstream(dir / "doorways.csv")
      << "# stereomap doorways 1: one line per doorway\nwall,x0_mm,y0_mm,x1_mm,y1_mm\n"
         "0,-762.0,12542.5,-762.0,13457.5\n1,762.0,8242.5,762.0,9157.5\n";
  auto d = read_doorways(dir / "doorways.csv");
  ASSERT_TRUE(d) << d.status().message();
  ASSERT_EQ(d->size(), 2u);
  EXPECT_EQ((*d)[1].wall, 1);
  EXPECT_DOUBLE_EQ((*d)[0].a_mm.x, -762.0);
  EXPECT_DOUBLE_EQ((*d)[0].b_mm.y, 13457.5);

  const std::string f = (dir / "bad.csv").string();
  auto expect_error = [&](const std::string& text, const std::string& message) {
    std::ofstream(f) << text;
    auto r = read_doorways(f);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.status().message(), f + message);
  };
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,1,2,3\n",
               ":2: has 4 fields, the header has 5");
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,1,nan,3,4\n",
               ":2: y0_mm = \"nan\": not a finite number");
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n1.5,1,2,3,4\n",
               ":2: wall = \"1.5\": must be a wall index (0, 1, ...)");
  // Long or far doorways: their cells are tested over the bounding box, so a 1e9 mm doorway
  // never finished, and past ~2e11 mm the cell index overflowed an int (issue 16's probe).
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,-762.0,0,1e9,1e9\n",
               ":2: x1_mm = 1e9: beyond the limit of ±100000000 mm (docs/formats.md#limits)");
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,0,0,30000,0\n",
               ":2: the doorway is 30000 mm long, more than the limit of 20000 mm "
               "(docs/formats.md#limits)");
  // fuzz/doorways_fuzzer: a carriage return inside a field was quoted as it was, breaking the
  // one-line message.
  expect_error("wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,1,2,-762\r5,4\n",
               ":2: x1_mm = \"-762\\r5\": not a finite number");
  expect_error("0,1,2,3,4\n", ":1: header lacks column wall (expected wall,x0_mm,y0_mm,x1_mm,y1_mm)");
  expect_error("# nothing\n", ": no header line (expected wall,x0_mm,y0_mm,x1_mm,y1_mm)");
  // The CSV rules (docs/formats.md#csv-files): columns by header name in any order, blanks
  // around fields, end-of-line comments, CRLF and a last line without its newline.
  std::ofstream(f) << "y1_mm, x1_mm ,wall,y0_mm,x0_mm\r\n\r\n9157.5,762.0,1,8242.5,762.0 # left\r\n"
                      "  13457.5 , -762 , 0 , 12542.5 , -762";
  auto reordered = read_doorways(f);
  ASSERT_TRUE(reordered) << reordered.status().message();
  ASSERT_EQ(reordered->size(), 2u);
  EXPECT_EQ((*reordered)[0].wall, 1);
  EXPECT_DOUBLE_EQ((*reordered)[0].a_mm.x, 762.0);
  EXPECT_DOUBLE_EQ((*reordered)[0].a_mm.y, 8242.5);
  EXPECT_DOUBLE_EQ((*reordered)[0].b_mm.y, 9157.5);
  EXPECT_EQ((*reordered)[1].wall, 0);
  EXPECT_DOUBLE_EQ((*reordered)[1].b_mm.y, 13457.5);
  auto missing = read_doorways(dir / "absent.csv");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().message(), (dir / "absent.csv").string() + ": no such file");
  fs::remove_all(dir);
}

TEST(EvalInputs, GroundTruthFromADataSetOrItsGtFolder) {
  const fs::path dir = fresh_dir("gt");
  fs::create_directories(dir / "gt");
  ASSERT_TRUE(write_ros_map(dir / "gt" / "map", ros(2, 2, 0, 0)));
  auto missing = read_ground_truth(dir);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.status().message(), (dir / "gt" / "visible.yaml").string() + ": no such file");
  ASSERT_TRUE(write_ros_map(dir / "gt" / "visible", ros(2, 2, 0, 0)));
  for (const fs::path& p : {dir, dir / "gt"}) {
    auto gt = read_ground_truth(p);
    ASSERT_TRUE(gt) << gt.status().message();
    EXPECT_EQ(gt->dir, dir / "gt");
    EXPECT_FALSE(gt->has_doorways);
  }
  std::ofstream(dir / "gt" / "doorways.csv") << "wall,x0_mm,y0_mm,x1_mm,y1_mm\n0,0,0,100,0\n";
  auto gt = read_ground_truth(dir);
  ASSERT_TRUE(gt);
  EXPECT_TRUE(gt->has_doorways);
  EXPECT_EQ(gt->maps.doorways.size(), 1u);
  auto none = read_ground_truth(dir / "nope");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.status().message(), (dir / "nope").string() + ": no such folder");
  fs::remove_all(dir);
}

// fuzz/eval_fuzzer: a visible.yaml whose origin lies 6 km from gt/map's (a 300-byte change)
// made eval work over the 3·10^6 empty cells between them. The visible map is part of the full
// one; one that leaves its extent is refused.
TEST(EvalInputs, VisibleGroundTruthOutsideTheFullOneIsRefused) {
  const fs::path dir = fresh_dir("gt_extent");
  fs::create_directories(dir / "gt");
  ASSERT_TRUE(write_ros_map(dir / "gt" / "map", ros(4, 3, -0.2, -0.1)));
  ASSERT_TRUE(write_ros_map(dir / "gt" / "visible", ros(2, 2, -0.1, 0.0)));  // inside
  ASSERT_TRUE(read_ground_truth(dir));
  for (const RosMap& outside : {ros(4, 3, -6276.6, -0.1), ros(4, 3, -0.1, -0.1), ros(5, 3, -0.2, -0.1)}) {
    ASSERT_TRUE(write_ros_map(dir / "gt" / "visible", outside));
    auto gt = read_ground_truth(dir);
    ASSERT_FALSE(gt);
    EXPECT_EQ(gt.status().message(),
              (dir / "gt" / "visible.yaml").string() +
                  ": extends outside gt/map.yaml's extent (the visible ground truth is part of "
                  "the full one)");
  }
  fs::remove_all(dir);
}

TEST(EvalInputs, RunMapsNameTheMissingFile) {
  const fs::path dir = fresh_dir("run");
  auto r = read_run_maps(dir);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), (dir / "map.yaml").string() + ": no such file");
  ASSERT_TRUE(write_ros_map(dir / "map", ros(2, 2, 0, 0)));
  r = read_run_maps(dir);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), (dir / "detections.yaml").string() + ": no such file");
  ASSERT_TRUE(write_ros_map(dir / "detections", ros(2, 2, 0, 0)));
  r = read_run_maps(dir);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_FALSE(r->sonar);
  ASSERT_TRUE(write_ros_map(dir / "sonar", ros(3, 2, -0.1, 0)));
  r = read_run_maps(dir);
  ASSERT_TRUE(r);
  ASSERT_TRUE(r->sonar);
  EXPECT_EQ(r->sonar->origin, (mapping::CellIndex{-1, 0}));
  // A PGM named by the YAML but gone.
  fs::remove(dir / "map.pgm");
  r = read_run_maps(dir);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().message(), (dir / "map.pgm").string() + ": no such file");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereomap::io
