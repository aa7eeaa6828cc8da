#include "stereomap/io/plane_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

class PlaneData : public testing::TempDirTest {
 protected:
  PlaneData() : TempDirTest("stereomap_cd_") {}
};

std::vector<CdFrame> sample_frames() {
  std::vector<CdFrame> frames;
  CdFrame a{3, -2, 270, {}};
  a.objects.push_back({1, 1133, {{4, 5, 0.7}, {4, 6, 1.0}}});
  a.objects.push_back({2, 1194, {{-1, 9, 0.8123}}});
  frames.push_back(a);
  frames.push_back({3, -1, 271, {}});  // saw nothing
  CdFrame c{-7, 0, 0, {}};
  c.objects.push_back({1, 2500, {{-12, 3, 0.12}, {-12, 4, 0.5}, {-13, 5, 0.97}}});
  frames.push_back(c);
  return frames;
}

TEST_F(PlaneData, BytesAreExactlyTheContractsFormat) {
  auto w = PlaneDataWriter::create(dir_ / "map.cd", 100);
  ASSERT_TRUE(w.has_value()) << w.status().message();
  for (const CdFrame& f : sample_frames()) ASSERT_TRUE(w->write(f).is_ok());
  ASSERT_TRUE(w->close().is_ok());
  const std::string header =
      "# stereomap-cd 1 resolution_mm=100 units: robot x y in cells, theta in whole degrees "
      "0-359, distance in mm\n";
  const std::string records =
      "3 -2 270 1 1133\n4 5 0.7000;4 6 1.0000;\n\n"
      "3 -2 270 2 1194\n-1 9 0.8123;\n\n"
      "3 -1 271 -1 -1\n\n"
      "-7 0 0 1 2500\n-12 3 0.1200;-12 4 0.5000;-13 5 0.9700;\n\n";
  EXPECT_EQ(slurp(dir_ / "map.cd"), header + records);
  EXPECT_EQ(w->frames(), 3u);
  EXPECT_EQ(w->record_bytes(), records.size());
  EXPECT_DOUBLE_EQ(w->bytes_per_frame(), static_cast<double>(records.size()) / 3.0);
}

TEST_F(PlaneData, RoundTrip) {
  auto w = PlaneDataWriter::create(dir_ / "map.cd", 50);
  ASSERT_TRUE(w.has_value());
  const auto frames = sample_frames();
  for (const CdFrame& f : frames) ASSERT_TRUE(w->write(f).is_ok());
  auto r = read_plane_data(dir_ / "map.cd");
  ASSERT_TRUE(r.has_value()) << r.status().message();
  EXPECT_FALSE(r->truncated);
  EXPECT_EQ(r->resolution_mm, 50.0);
  EXPECT_EQ(r->frames, frames);  // the probabilities above have at most 4 decimals
}

TEST_F(PlaneData, AppendingGoesOnAsOneWriterWould) {
  const auto frames = sample_frames();
  auto one = PlaneDataWriter::create(dir_ / "one.cd", 100);
  for (const CdFrame& f : frames) ASSERT_TRUE(one->write(f).is_ok());
  ASSERT_TRUE(one->close().is_ok());
  {
    auto first = PlaneDataWriter::create(dir_ / "two.cd", 100);
    ASSERT_TRUE(first->write(frames[0]).is_ok());
  }
  auto rest = PlaneDataWriter::append_to(dir_ / "two.cd", 1);
  ASSERT_TRUE(rest.has_value()) << rest.status().message();
  for (std::size_t k = 1; k < frames.size(); ++k) ASSERT_TRUE(rest->write(frames[k]).is_ok());
  EXPECT_EQ(rest->frames(), frames.size());
  ASSERT_TRUE(rest->close().is_ok());
  EXPECT_EQ(slurp(dir_ / "two.cd"), slurp(dir_ / "one.cd"));
  EXPECT_EQ(slurp(dir_ / "one.cd").substr(0, cd_header_line(100).size()), cd_header_line(100));
  EXPECT_FALSE(PlaneDataWriter::append_to(dir_ / "no" / "such.cd", 0).has_value());
}

TEST_F(PlaneData, ParsingBytesIsReadingTheFile) {
  auto w = PlaneDataWriter::create(dir_ / "map.cd", 100);
  for (const CdFrame& f : sample_frames()) ASSERT_TRUE(w->write(f).is_ok());
  ASSERT_TRUE(w->close().is_ok());
  auto parsed = parse_plane_data(slurp(dir_ / "map.cd"), "bytes");
  ASSERT_TRUE(parsed.has_value()) << parsed.status().message();
  EXPECT_EQ(parsed->frames, sample_frames());
  auto bad = parse_plane_data("# stereomap-cd 1 resolution_mm=100\n1 2\n\n", "topic/x");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.status().message().substr(0, 10), "topic/x:2:");
}

TEST_F(PlaneData, EveryTruncationReadsAPrefixAndIsReported) {
  // Cut the file at every byte: the reader never fails, returns a prefix of the records, and
  // reports truncation unless the cut falls exactly between records.
  {
    auto w = PlaneDataWriter::create(dir_ / "full.cd", 100);
    for (const CdFrame& f : sample_frames()) ASSERT_TRUE(w->write(f).is_ok());
  }
  const std::string full = slurp(dir_ / "full.cd");
  const std::size_t header = full.find('\n') + 1;
  std::vector<std::size_t> boundaries{header};
  for (const CdFrame& f : sample_frames()) {
    for (std::size_t k = 0; k < std::max<std::size_t>(1, f.objects.size()); ++k) {
      CdFrame one = f;
      if (!f.objects.empty()) one.objects = {f.objects[k]};
      boundaries.push_back(boundaries.back() + format_cd_frame(one).size());
    }
  }
  ASSERT_EQ(boundaries.back(), full.size());
  const auto all = read_plane_data(dir_ / "full.cd");
  for (std::size_t cut = header; cut <= full.size(); ++cut) {
    std::ofstream(dir_ / "cut.cd", std::ios::binary) << full.substr(0, cut);
    auto r = read_plane_data(dir_ / "cut.cd");
    ASSERT_TRUE(r.has_value()) << "cut at " << cut << ": " << r.status().message();
    const bool on_boundary =
        std::find(boundaries.begin(), boundaries.end(), cut) != boundaries.end();
    EXPECT_EQ(r->truncated, !on_boundary) << "cut at " << cut;
    if (r->truncated) {
      EXPECT_NE(r->truncation.find("cut.cd:"), std::string::npos);
    }
    // A prefix: every frame but the last equal, the last one a prefix of its objects.
    ASSERT_LE(r->frames.size(), all->frames.size());
    for (std::size_t i = 0; i < r->frames.size(); ++i) {
      const CdFrame& got = r->frames[i];
      const CdFrame& want = all->frames[i];
      EXPECT_EQ(got.robot_x, want.robot_x);
      ASSERT_LE(got.objects.size(), want.objects.size());
      if (i + 1 < r->frames.size()) {
        EXPECT_EQ(got, want);
      }
      for (std::size_t k = 0; k < got.objects.size(); ++k) EXPECT_EQ(got.objects[k], want.objects[k]);
    }
  }
}

TEST_F(PlaneData, CorruptionBeforeTheEndIsAnErrorWithItsLine) {
  const std::string header = "# stereomap-cd 1 resolution_mm=100 units: whatever\n";
  struct Case { std::string body; std::string expect; };
  const Case cases[] = {
      {"1 2 3 1\n4 5 1.0000;\n\n", ":2: expected 'robot.x"},
      {"1 2 3 1 100\n4 x 1.0000;\n\n", ":3: expected 'cell.x cell.y probability;'"},
      {"1 2 3 1 100\n4 5 1.5;\n\n", ":3: probability must be in [0, 1]"},
      {"1 2 400 1 100\n4 5 1.0;\n\n", ":2: robot.theta must be in 0..359"},
      {"1 2 3 1 100\n4 5 1.0;\nnot blank\n", ":4: expected a blank line"},
      {"1 2 3 2 100\n4 5 1.0;\n\n", ":2: object# 2 does not follow"},
      {"1 2 3 -1 5\n\n", ":2: a record with object# -1 must have distance -1"},
      {"1 2 3 1 100\n4 5 1.0;\n\n9 2 3 2 100\n4 5 1.0;\n\n", ":5: robot pose differs"},
  };
  for (const Case& c : cases) {
    std::ofstream(dir_ / "bad.cd", std::ios::binary) << header << c.body;
    auto r = read_plane_data(dir_ / "bad.cd");
    ASSERT_FALSE(r.has_value()) << c.body;
    EXPECT_NE(r.status().message().find("bad.cd" + c.expect), std::string::npos)
        << r.status().message();
  }
  std::ofstream(dir_ / "nohdr.cd") << "1 2 3 -1 -1\n\n";
  EXPECT_NE(read_plane_data(dir_ / "nohdr.cd").status().message().find("not a stereomap .cd"),
            std::string::npos);
  EXPECT_NE(read_plane_data(dir_ / "absent.cd").status().message().find("absent.cd"),
            std::string::npos);
  // Extra '#' lines and a cells line without the trailing ';' are accepted.
  std::ofstream(dir_ / "ok.cd") << header << "# comment\n1 2 3 1 100\n4 5 1.0; 6 7 0.5\n\n";
  auto ok = read_plane_data(dir_ / "ok.cd");
  ASSERT_TRUE(ok.has_value()) << ok.status().message();
  EXPECT_EQ(ok->frames[0].objects[0].cells.size(), 2u);
}

TEST_F(PlaneData, WriterErrorsNameThePath) {
  auto w = PlaneDataWriter::create(dir_ / "missing_dir" / "map.cd", 100);
  ASSERT_FALSE(w.has_value());
  EXPECT_NE(w.status().message().find("missing_dir/map.cd"), std::string::npos);
  EXPECT_FALSE(PlaneDataWriter::create(dir_ / "x.cd", 0).has_value());
}

TEST(CdFrames, PoseCellsHeadingsAndOverlayProbabilities) {
  const mapping::GridGeometry g{100};
  EXPECT_EQ(cd_frame_at({-1, 250, deg_to_rad(-90)}, g), (CdFrame{-1, 2, 270, {}}));
  EXPECT_EQ(cd_frame_at({0, 0, deg_to_rad(359.6)}, g).robot_theta_deg, 0);
  EXPECT_EQ(cd_frame_at({0, 0, deg_to_rad(180)}, g).robot_theta_deg, 180);
  EXPECT_EQ(cd_frame_at({0, 0, deg_to_rad(-180)}, g).robot_theta_deg, 180);

  // Two segments; the second lies outside the raster window and is left out.
  auto raster = mapping::FrameRasterizer::create(g, mapping::RasterOptions{1000});
  const std::vector<mapping::WorldSegment> segs{{{450, -50}, {450, 150}, 1133.4, 0},
                                                {{50000, 0}, {50000, 100}, 49000, 1}};
  mapping::FrameCells cells;
  raster->rasterize({50, 50}, segs, {}, cells);
  auto occ = mapping::OccupancyGrid::create(g);
  occ->update(cells);
  const CdFrame f = make_cd_frame({50, 50, 0}, segs, cells, &*occ, g);
  ASSERT_EQ(f.objects.size(), 1u);
  EXPECT_EQ(f.objects[0].object, 1);
  EXPECT_EQ(f.objects[0].distance_mm, 1133);
  ASSERT_EQ(f.objects[0].cells.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const CdCell& c = f.objects[0].cells[static_cast<std::size_t>(k)];
    EXPECT_EQ(c.x, 4);
    EXPECT_EQ(c.y, k - 1);
    EXPECT_NEAR(c.probability, 0.7, 1e-6);  // after this frame's update
  }
  const CdFrame plain = make_cd_frame({50, 50, 0}, segs, cells, nullptr, g);
  EXPECT_EQ(plain.objects[0].cells[0].probability, 1.0);
  // Nothing in the window: the frame is the -1 record.
  mapping::FrameCells none;
  raster->rasterize({50, 50}, std::span(segs).subspan(1), {}, none);
  EXPECT_TRUE(make_cd_frame({50, 50, 0}, std::span(segs).subspan(1), none, nullptr, g)
                  .objects.empty());
}

// Cells sorted as parse_cd_free_line returns them: by y, then x.
std::vector<mapping::CellIndex> by_rows(std::vector<mapping::CellIndex> cells) {
  std::sort(cells.begin(), cells.end(), [](mapping::CellIndex a, mapping::CellIndex b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return cells;
}

TEST(CdFreeLine, RunsAlongXPerRowInAscendingY) {
  // y
  //  2   . . . . .
  //  1   m m . m .      runs (-1, 2) and (2, 1)
  //  0   . . . . .
  // -3   . m m m m      run (0, 4)
  //     -1 0 1 2 3  x
  const std::vector<mapping::CellIndex> misses{{2, 1}, {0, -3}, {-1, 1}, {3, -3},
                                               {1, -3}, {0, 1}, {2, -3}};
  EXPECT_EQ(format_cd_free_line(misses), "#free -3 0 4;1 -1 2 2 1\n");
  EXPECT_EQ(format_cd_free_line({}), "#free\n");
  // A cell given twice is written once.
  EXPECT_EQ(format_cd_free_line(std::vector<mapping::CellIndex>{{5, 5}, {5, 5}, {6, 5}}),
            "#free 5 5 2\n");
}

TEST(CdFreeLine, RoundTripsThroughTheParser) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::uniform_int_distribution<int> coord(-20, 20);
    std::vector<mapping::CellIndex> misses;
    for (int k = std::uniform_int_distribution<int>(0, 300)(rng); k > 0; --k) {
      misses.push_back({coord(rng), coord(rng)});
    }
    std::sort(misses.begin(), misses.end());
    misses.erase(std::unique(misses.begin(), misses.end()), misses.end());
    std::string line = format_cd_free_line(misses);
    ASSERT_EQ(line.back(), '\n');
    line.pop_back();
    auto back = parse_cd_free_line(line);
    ASSERT_TRUE(back.has_value()) << back.status().message() << " in " << line;
    EXPECT_EQ(*back, by_rows(misses)) << line;
  }
}

TEST(CdFreeLine, MalformedLinesSayWhatIsWrong) {
  auto message = [](std::string_view line) {
    auto r = parse_cd_free_line(line);
    return r.has_value() ? std::string("ok") : r.status().message();
  };
  EXPECT_EQ(message("#free 1 0 2;"), "ok");  // a trailing ';' is tolerated
  EXPECT_EQ(message("#freely"), "#free line: '#free' must be followed by a blank");
  EXPECT_EQ(message("#free 1 0"), "#free line: row 1: expected 'x0 n' pairs (integers)");
  EXPECT_EQ(message("#free 1"), "#free line: row 1: a row needs at least one 'x0 n' run");
  EXPECT_EQ(message("#free 1 0 0"), "#free line: row 1: a run's length must be in [1, 1073741825]");
  EXPECT_EQ(message("#free 1 0 2 2 1"), "#free line: row 1: runs must ascend without touching");
  EXPECT_EQ(message("#free 1 0 2;1 5 1"), "#free line: row 2: rows must be in ascending y, each once");
  EXPECT_EQ(message("#free 1 0 x"), "#free line: row 1: expected 'x0 n' pairs (integers)");
  EXPECT_EQ(message("#free 1 536870912 2"), "#free line: row 1: cell x is out of range");
  EXPECT_EQ(message("#free 1 0 5000000"), "#free line: more than 4194304 cells");
  // -2^63 parses as a long, and std::abs of it is undefined (finding 19): refused as out of range.
  EXPECT_EQ(message("#free -9223372036854775808 0 1"), "#free line: row 1: cell y is out of range");
  EXPECT_EQ(message("#free 1 -9223372036854775808 1"), "#free line: row 1: cell x is out of range");
}

// The same for the records' robot and object cells (finding 19).
TEST(CdRecords, TheSmallestLongIsARangeErrorNotUndefined) {
  for (const char* text : {"-9223372036854775808 0 0 1 100\n0 0 1.0000;\n\n",
                           "0 -9223372036854775808 0 1 100\n0 0 1.0000;\n\n",
                           "0 0 0 1 100\n-9223372036854775808 0 1.0000;\n\n",
                           "0 0 0 1 100\n0 -9223372036854775808 1.0000;\n\n"}) {
    auto r = parse_plane_data(std::string("# stereomap-cd 1 resolution_mm=100\n") + text, "m.cd");
    ASSERT_FALSE(r.has_value()) << text;
    EXPECT_NE(r.status().message().find("out of range"), std::string::npos) << r.status().message();
  }
}

TEST_F(PlaneData, FreeLinesFollowTheRecordsAndReadersSkipThem) {
  const auto frames = sample_frames();
  const std::vector<std::vector<mapping::CellIndex>> misses{{{4, 3}, {4, 4}, {3, 4}}, {}, {{-9, 2}}};
  auto w = PlaneDataWriter::create(dir_ / "map.cd", 100);
  ASSERT_TRUE(w.has_value());
  for (std::size_t k = 0; k < frames.size(); ++k) ASSERT_TRUE(w->write(frames[k], &misses[k]).is_ok());
  ASSERT_TRUE(w->close().is_ok());
  const std::string text = slurp(dir_ / "map.cd");
  const std::string records =
      "3 -2 270 1 1133\n4 5 0.7000;4 6 1.0000;\n\n"
      "3 -2 270 2 1194\n-1 9 0.8123;\n\n"
      "#free 3 4 1;4 3 2\n"
      "3 -1 271 -1 -1\n\n"
      "#free\n"
      "-7 0 0 1 2500\n-12 3 0.1200;-12 4 0.5000;-13 5 0.9700;\n\n"
      "#free 2 -9 1\n";
  EXPECT_EQ(text, cd_header_line(100) + records);
  // format_cd_frame gives each frame's bytes as the writer appends them (the live viewer sends
  // those).
  std::string formatted;
  for (std::size_t k = 0; k < frames.size(); ++k) formatted += format_cd_frame(frames[k], &misses[k]);
  EXPECT_EQ(formatted, records);
  // bytes_per_frame counts the records only, as the thesis's figure does.
  const std::size_t free_bytes = std::string("#free 3 4 1;4 3 2\n#free\n#free 2 -9 1\n").size();
  EXPECT_EQ(w->record_bytes(), records.size() - free_bytes);
  EXPECT_EQ(w->free_line_bytes(), free_bytes);
  // The records read back as without the lines (the thesis's reader skips '#' lines too).
  auto r = read_plane_data(dir_ / "map.cd");
  ASSERT_TRUE(r.has_value()) << r.status().message();
  EXPECT_FALSE(r->truncated);
  EXPECT_EQ(r->frames, frames);
  // Each frame's line gives back its misses.
  std::size_t frame = 0;
  for (std::size_t at = text.find("\n#free"); at != std::string::npos;
       at = text.find("\n#free", at + 1), ++frame) {
    const std::size_t eol = text.find('\n', at + 1);
    auto cells = parse_cd_free_line(std::string_view(text).substr(at + 1, eol - at - 1));
    ASSERT_TRUE(cells.has_value()) << cells.status().message();
    ASSERT_LT(frame, misses.size());
    EXPECT_EQ(*cells, by_rows(misses[frame]));
  }
  EXPECT_EQ(frame, misses.size());
  // Without misses nothing is added: the bytes are those of BytesAreExactlyTheContractsFormat.
  auto plain = PlaneDataWriter::create(dir_ / "plain.cd", 100);
  for (const CdFrame& f : frames) ASSERT_TRUE(plain->write(f, nullptr).is_ok());
  ASSERT_TRUE(plain->close().is_ok());
  EXPECT_EQ(slurp(dir_ / "plain.cd").find('#', 1), std::string::npos);
  EXPECT_EQ(plain->free_line_bytes(), 0u);
}

}  // namespace
}  // namespace stereomap::io
