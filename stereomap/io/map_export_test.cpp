#include "stereomap/io/map_export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "stereomap/io/test_dir.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;
using mapping::CellBox;
using mapping::CellIndex;

class MapExport : public testing::TempDirTest {
 protected:
  MapExport() : TempDirTest("stereomap_export_") {}
};

// An independent reader, sharing no code with io/ros_map.cpp: a binary PGM (P5) with optional
// '#' comments in the header, and a YAML file read line by line as `key: value`.
struct PlainPgm {
  int width = 0, height = 0, maxval = 0;
  std::vector<unsigned char> pixels;  // row 0 = first row in the file = top of the map
  unsigned char at(int col, int row) const {
    return pixels[static_cast<std::size_t>(row * width + col)];
  }
};

PlainPgm read_pgm_by_hand(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  PlainPgm pgm;
  std::size_t i = 0;
  auto token = [&]() {
    for (;;) {
      while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
      if (i < bytes.size() && bytes[i] == '#') {
        while (i < bytes.size() && bytes[i] != '\n') ++i;
        continue;
      }
      break;
    }
    std::string t;
    while (i < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[i]))) t += bytes[i++];
    return t;
  };
  EXPECT_EQ(token(), "P5");
  pgm.width = std::stoi(token());
  pgm.height = std::stoi(token());
  pgm.maxval = std::stoi(token());
  ++i;  // exactly one whitespace byte before the raster
  pgm.pixels.assign(bytes.begin() + static_cast<std::ptrdiff_t>(i), bytes.end());
  EXPECT_EQ(pgm.pixels.size(), static_cast<std::size_t>(pgm.width * pgm.height));
  return pgm;
}

std::map<std::string, std::string> read_yaml_by_hand(const fs::path& p) {
  std::ifstream in(p);
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos || line[0] == '#') continue;
    std::string v = line.substr(colon + 1);
    v.erase(0, v.find_first_not_of(' '));
    kv[line.substr(0, colon)] = v;
  }
  return kv;
}

std::vector<double> numbers_in(const std::string& list) {  // "[a, b, c]"
  std::vector<double> out;
  std::string s = list;
  for (char& c : s)
    if (c == '[' || c == ']' || c == ',') c = ' ';
  std::istringstream in(s);
  for (double v; in >> v;) out.push_back(v);
  return out;
}

mapping::OccupancyGrid sample_grid() {
  auto g = mapping::OccupancyGrid::create(mapping::GridGeometry{100});
  // Occupied (-3, -2) after two hits, free (0, -2) after four misses, uncertain (1, -1) after
  // one miss, unknown everywhere else.
  mapping::FrameCells hit, miss, once;
  hit.hits = {{-3, -2}};
  miss.misses = {{0, -2}};
  once.misses = {{1, -1}};
  for (int i = 0; i < 2; ++i) g->update(hit);
  for (int i = 0; i < 4; ++i) g->update(miss);
  g->update(once);
  return std::move(*g);
}

TEST_F(MapExport, PgmAndYamlReadBackByAnIndependentReader) {
  const auto grid = sample_grid();
  const CellBox box{-4, -3, 1, -1};  // 6 × 3 cells, origin at world (-0.4 m, -0.3 m)
  ASSERT_TRUE(write_ros_map(dir_ / "map", occupancy_to_ros_map(grid, box)).is_ok());
  const PlainPgm pgm = read_pgm_by_hand(dir_ / "map.pgm");
  EXPECT_EQ(pgm.width, 6);
  EXPECT_EQ(pgm.height, 3);
  EXPECT_EQ(pgm.maxval, 255);
  // The file's first row is the top of the map (y = -1), its last the bottom (y = -3).
  const std::vector<std::vector<int>> expected{
      {205, 205, 205, 205, 205, 205},  // y = -1: (1, -1) uncertain -> unknown
      {205, 0, 205, 205, 254, 205},    // y = -2: (-3, -2) occupied, (0, -2) free
      {205, 205, 205, 205, 205, 205},  // y = -3
  };
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 6; ++col)
      EXPECT_EQ(pgm.at(col, row), expected[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)])
          << col << "," << row;
  const auto yaml = read_yaml_by_hand(dir_ / "map.yaml");
  EXPECT_EQ(yaml.at("image"), "map.pgm");
  EXPECT_DOUBLE_EQ(std::stod(yaml.at("resolution")), 0.1);
  const auto origin = numbers_in(yaml.at("origin"));
  ASSERT_EQ(origin.size(), 3u);
  EXPECT_NEAR(origin[0], -0.4, 1e-12);
  EXPECT_NEAR(origin[1], -0.3, 1e-12);
  EXPECT_EQ(origin[2], 0.0);
  EXPECT_EQ(yaml.at("negate"), "0");
  EXPECT_DOUBLE_EQ(std::stod(yaml.at("occupied_thresh")), 0.65);
  EXPECT_DOUBLE_EQ(std::stod(yaml.at("free_thresh")), 0.196);
  // Contract: map cell (0, 0) is world cell (round(origin_x·1000/res), round(origin_y·1000/res)).
  EXPECT_EQ(std::lround(origin[0] * 1000 / 100), box.min_x);
  EXPECT_EQ(std::lround(origin[1] * 1000 / 100), box.min_y);
}

TEST_F(MapExport, DetectionsAreOccupiedOrUnknownAndEmptyGridsStillExport) {
  auto d = mapping::DetectionGrid::create(mapping::GridGeometry{100});
  d->set_hits({2, 3}, 4);
  d->set_hits({3, 3}, 0);
  const RosMap m = detections_to_ros_map(*d, d->bounds());
  ASSERT_EQ(m.cells.width(), 2);
  EXPECT_EQ(m.cells(0, 0), kPgmOccupied);
  EXPECT_EQ(m.cells(1, 0), kPgmUnknown);
  EXPECT_NEAR(m.origin_x_m, 0.2, 1e-12);
  auto empty = mapping::OccupancyGrid::create(mapping::GridGeometry{100});
  const RosMap e = occupancy_to_ros_map(*empty, empty->bounds());
  EXPECT_EQ(e.cells.width(), 1);
  EXPECT_EQ(e.cells(0, 0), kPgmUnknown);
  EXPECT_TRUE(write_ros_map(dir_ / "empty", e).is_ok());
}

TEST_F(MapExport, MapsAddBackIntoGridsCellForCell) {
  const auto grid = sample_grid();
  ASSERT_TRUE(write_ros_map(dir_ / "map", occupancy_to_ros_map(grid, {-4, -3, 1, -1})).is_ok());
  auto back = read_ros_map(dir_ / "map.yaml");
  ASSERT_TRUE(back.has_value());
  auto merged = mapping::OccupancyGrid::create(mapping::GridGeometry{100});
  ASSERT_TRUE(add_ros_map(*back, "map.yaml", *merged).is_ok());
  EXPECT_NEAR(*merged->probability({-3, -2}), 0.97, 1e-6);  // occupied: the upper clamp
  EXPECT_NEAR(*merged->probability({0, -2}), 0.12, 1e-6);   // free: the lower clamp
  EXPECT_FALSE(merged->known({1, -1}));                     // uncertain was written unknown
  // A second map saying "free" where the first said "occupied": log-odds add.
  RosMap other = *back;
  other.cells(1, 1) = kPgmFree;  // world (-3, -2)
  auto two = mapping::OccupancyGrid::create(mapping::GridGeometry{100});
  ASSERT_TRUE(add_ros_map(*back, "a", *two).is_ok());
  ASSERT_TRUE(add_ros_map(other, "b", *two).is_ok());
  // odds 97/3 · 12/88 = 4.409: p = 0.815
  EXPECT_NEAR(*two->probability({-3, -2}), (97.0 / 3 * 12 / 88) / (1 + 97.0 / 3 * 12 / 88), 1e-5);
  auto det = mapping::DetectionGrid::create(mapping::GridGeometry{100});
  ASSERT_TRUE(add_ros_map(*back, "a", *det).is_ok());
  ASSERT_TRUE(add_ros_map(*back, "b", *det).is_ok());
  EXPECT_EQ(det->hits({-3, -2}), 2u);
  EXPECT_EQ(det->hits({0, -2}), 0u);
}

TEST_F(MapExport, ForeignMapsThatDoNotFitTheCellGridAreRefused) {
  RosMap m;
  m.cells = Image<std::uint8_t>(2, 2, kPgmUnknown);
  m.resolution_m = 0.05;
  EXPECT_NE(ros_map_cells(m, 100, "a.yaml").status().message().find(
                "a.yaml: resolution 0.05 m differs from 0.1 m"),
            std::string::npos);
  m.resolution_m = 0.1;
  m.origin_x_m = 0.03;
  EXPECT_NE(ros_map_cells(m, 100, "a.yaml").status().message().find("not on the world cell grid"),
            std::string::npos);
  m.origin_x_m = -1.2;
  m.origin_yaw_rad = 0.1;
  EXPECT_NE(ros_map_cells(m, 100, "a.yaml").status().message().find("yaw"), std::string::npos);
  m.origin_yaw_rad = 0;
  auto box = ros_map_cells(m, 100, "a.yaml");
  ASSERT_TRUE(box.has_value());
  EXPECT_EQ(*box, (CellBox{-12, 0, -11, 1}));
}

TEST_F(MapExport, PictureHasGreysBlackDetectionsBluePathAndMetreGrid) {
  const auto grid = sample_grid();
  auto det = mapping::DetectionGrid::create(mapping::GridGeometry{100});
  det->set_hits({-3, -2}, 1);
  MapPicture pic;
  pic.overlay = &grid;
  pic.detections = &*det;
  pic.robot_paths = {{{550, 550}, {850, 550}}};
  pic.box = {-10, -10, 9, 9};  // exactly -1 m .. +1 m on both axes
  MapPngOptions o;
  o.pixels_per_cell = 10;
  auto img = render_map(pic, 100, o);
  ASSERT_TRUE(img.has_value()) << img.status().message();
  // Plot of 2 m × 2 m at 10 px per 100 mm = 200 × 200 px, placed at (52, 26).
  EXPECT_EQ(img->cols, 52 + 200 + 16);
  EXPECT_EQ(img->rows, 26 + 200 + 42);
  auto pixel = [&](double x_mm, double y_mm) {
    const int c = 52 + static_cast<int>(std::floor((x_mm + 1000) * 0.1));
    const int r = 26 + static_cast<int>(std::floor((1000 - y_mm) * 0.1));
    return img->at<cv::Vec3b>(r, c);
  };
  EXPECT_EQ(pixel(-250, -150), cv::Vec3b(0, 0, 0));  // detection at cell (-3, -2)
  const int free_grey = static_cast<int>(std::lround(245 - 165 * (16.0 / 97)));
  EXPECT_EQ(pixel(50, -150), cv::Vec3b(free_grey, free_grey, free_grey));  // free (0, -2)
  const int mid_grey = static_cast<int>(std::lround(245 - 165 * 0.4));
  EXPECT_EQ(pixel(150, -50), cv::Vec3b(mid_grey, mid_grey, mid_grey));  // uncertain (1, -1)
  EXPECT_EQ(pixel(450, -450), cv::Vec3b(255, 255, 255));                // unknown
  EXPECT_EQ(pixel(700, 550), cv::Vec3b(255, 0, 0));                     // the path, blue
  EXPECT_EQ(img->at<cv::Vec3b>(26 + 100, 52 + 30), cv::Vec3b(190, 190, 190));  // y = 0 line
  EXPECT_EQ(img->at<cv::Vec3b>(26 + 30, 52 + 100), cv::Vec3b(190, 190, 190));  // x = 0 line
  // Written as a PNG that decodes to the same picture.
  ASSERT_TRUE(write_map_png(dir_ / "map.png", pic, 100, o).is_ok());
  const cv::Mat back = cv::imread((dir_ / "map.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, *img, cv::NORM_INF), 0.0);
  // Automatic box and bad options.
  pic.box = {};
  EXPECT_TRUE(render_map(pic, 100).has_value());
  o.pixels_per_cell = 0;
  EXPECT_NE(render_map(pic, 100, o).status().message().find("png.pixels_per_cell = 0"),
            std::string::npos);
}

}  // namespace
}  // namespace stereomap::io
