#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

#include "stereomap/io/ros_map.h"

namespace stereomap::io {
namespace {

namespace fs = std::filesystem;

TEST(RosMap, PgmBytesPutLargestYFirstAndRoundTrip) {
  fs::path dir = fs::temp_directory_path() / "stereomap_ros_map_test";
  fs::create_directories(dir);
  RosMap map;
  map.cells = Image<std::uint8_t>(3, 2, kPgmUnknown);
  map.cells(0, 0) = kPgmOccupied;  // bottom-left
  map.cells(2, 1) = kPgmFree;      // top-right
  map.resolution_m = 0.1;
  map.origin_x_m = -1.5;
  map.origin_y_m = 2.0;
  ASSERT_TRUE(write_ros_map(dir / "map", map).is_ok());
  // Raw bytes: the header, then the top row (y = 1) first.
  std::ifstream in(dir / "map.pgm", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string header = "P5\n3 2\n255\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  const auto* px = reinterpret_cast<const unsigned char*>(bytes.data() + header.size());
  EXPECT_EQ(px[0], kPgmUnknown);
  EXPECT_EQ(px[2], kPgmFree);
  EXPECT_EQ(px[3], kPgmOccupied);
  auto back = read_ros_map(dir / "map.yaml");
  ASSERT_TRUE(back.has_value()) << back.status().message();
  EXPECT_EQ(back->cells, map.cells);
  EXPECT_DOUBLE_EQ(back->origin_x_m, -1.5);
  EXPECT_DOUBLE_EQ(back->resolution_m, 0.1);
  fs::remove_all(dir);
}

TEST(RosMap, MissingFieldsAreNamed) {
  fs::path dir = fs::temp_directory_path() / "stereomap_ros_map_test2";
  fs::create_directories(dir);
  std::ofstream(dir / "m.yaml") << "image: m.pgm\n";
  auto r = read_ros_map(dir / "m.yaml");
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.status().message().find("resolution"), std::string::npos);
  std::ofstream(dir / "n.yaml") << "image: absent.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n";
  auto n = read_ros_map(dir / "n.yaml");
  ASSERT_FALSE(n.has_value());
  EXPECT_NE(n.status().message().find("absent.pgm"), std::string::npos);
  // fuzz/map_yaml_fuzzer: a list for `image` threw from yaml-cpp past the reader (terminate).
  std::ofstream(dir / "l.yaml") << "image: [-0.2, -0.3]\nresolution: 0.1\norigin: [0, 0, 0]\n";
  auto l = read_ros_map(dir / "l.yaml");
  ASSERT_FALSE(l.has_value());
  EXPECT_EQ(l.status().message(), (dir / "l.yaml").string() + ": image must be a file name");
  // fuzz/map_yaml_fuzzer: a CR in the image name went into every message quoting the path.
  std::ofstream(dir / "c.yaml") << "image: \"m\\rpgm\"\nresolution: 0.1\norigin: [0, 0, 0]\n";
  auto c = read_ros_map(dir / "c.yaml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.status().message(), (dir / "c.yaml").string() +
                                      ": image = \"m\\rpgm\": a file name without control characters");
  fs::remove_all(dir);
}

// fuzz/eval_fuzzer finding 11: origin [.NAN, …] passed the on-the-grid test (every comparison
// with NaN is false) and was then cast to int (undefined behaviour) by eval and merge.
TEST(RosMap, NonFiniteNumbersAreRefused) {
  fs::path dir = fs::temp_directory_path() / "stereomap_ros_map_test3";
  fs::create_directories(dir);
  const std::pair<const char*, const char*> cases[] = {
      {"resolution: 0.1\norigin: [.NAN, -0.1, 0.0]\n", "origin must be three finite numbers"},
      {"resolution: 0.1\norigin: [0, -.inf, 0]\n", "origin must be three finite numbers"},
      {"resolution: 0.1\norigin: [0, 0, .nan]\n", "origin must be three finite numbers"},
      {"resolution: .inf\norigin: [0, 0, 0]\n", "resolution must be a finite number > 0"},
      {"resolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: .nan\n",
       "free_thresh and occupied_thresh must be in [0, 1]"},
      {"resolution: 0.1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n",
       "free_thresh and occupied_thresh must be in [0, 1]"},
  };
  for (const auto& [yaml, message] : cases) {
    std::ofstream(dir / "m.yaml", std::ios::trunc) << "image: m.pgm\n" << yaml;
    auto r = read_ros_map(dir / "m.yaml");
    ASSERT_FALSE(r.has_value()) << yaml;
    EXPECT_EQ(r.status().message(), (dir / "m.yaml").string() + ": " + message) << yaml;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace stereomap::io
