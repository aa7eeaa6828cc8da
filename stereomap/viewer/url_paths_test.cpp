#include "stereomap/viewer/url_paths.h"

#include <unistd.h>

#include <fstream>
#include <random>

#include <gtest/gtest.h>

namespace stereomap::viewer {
namespace {

namespace fs = std::filesystem;

// A run folder with a file, a subfolder, and symlinks in and out, beside a "secret" file that
// must never be reachable.
class RunFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    base_ = fs::temp_directory_path() / ("viewer-paths-" + std::to_string(::getpid()) + "-" +
                                         std::to_string(rd()));
    fs::create_directories(base_ / "run" / "gt");
    write(base_ / "run" / "map.cd", "# stereomap-cd 1 resolution_mm=100\n");
    write(base_ / "run" / "gt" / "map.yaml", "image: map.pgm\n");
    write(base_ / "secret.txt", "secret\n");
    // A sibling whose name starts like the run's: a string-prefix check would let it through.
    fs::create_directories(base_ / "run2");
    write(base_ / "run2" / "other.txt", "other\n");
    fs::create_symlink(base_ / "secret.txt", base_ / "run" / "out.txt");
    fs::create_symlink(base_, base_ / "run" / "up");
    fs::create_symlink("map.cd", base_ / "run" / "alias.cd");
    root_ = fs::canonical(base_ / "run");
  }
  void TearDown() override { fs::remove_all(base_); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

  fs::path base_;
  fs::path root_;
};

TEST(DecodeUrlPath, DecodesEscapes) {
  auto d = decode_url_path("gt/map%20one.yaml");
  ASSERT_TRUE(d);
  EXPECT_EQ(*d, "gt/map one.yaml");
  EXPECT_EQ(*decode_url_path("%2e%2E/x"), "../x");  // decoded here, refused by the resolver
  EXPECT_EQ(*decode_url_path("a+b"), "a+b");         // '+' is a space only in query strings
}

TEST(DecodeUrlPath, RefusesEncodedSeparatorsNulAndMalformedEscapes) {
  for (const char* raw : {"..%2fsecret.txt", "..%2Fsecret.txt", "..%5csecret.txt", "map%00.cd",
                          "map%zz.cd", "map%2", "map%", "%%32e"}) {
    EXPECT_FALSE(decode_url_path(raw)) << raw;
  }
}

TEST_F(RunFolder, ResolvesFilesInsideTheRun) {
  auto file = resolve_file_under(root_, "map.cd");
  ASSERT_TRUE(file) << file.status().message();
  EXPECT_EQ(*file, root_ / "map.cd");
  auto nested = resolve_file_under(root_, "gt/map.yaml");
  ASSERT_TRUE(nested);
  EXPECT_EQ(*nested, root_ / "gt" / "map.yaml");
  // A symlink that stays inside the run is fine; it resolves to its target.
  auto alias = resolve_file_under(root_, "alias.cd");
  ASSERT_TRUE(alias);
  EXPECT_EQ(*alias, root_ / "map.cd");
  // Out through a symlink and back in: the file itself is inside, so it is served.
  auto round_trip = resolve_file_under(root_, "up/run/map.cd");
  ASSERT_TRUE(round_trip);
  EXPECT_EQ(*round_trip, root_ / "map.cd");
}

TEST_F(RunFolder, RefusesEveryWayOut) {
  const char* attempts[] = {
      "../secret.txt", "gt/../../secret.txt", "./map.cd", "gt//map.yaml", "/etc/passwd",
      "", "gt\\..\\..\\secret.txt", "out.txt", "up/secret.txt",
      "../run2/other.txt", "..", ".",
  };
  for (const char* rel : attempts) {
    auto r = resolve_file_under(root_, rel);
    EXPECT_FALSE(r) << "'" << rel << "' resolved to " << (r ? r->string() : "");
  }
}

TEST_F(RunFolder, RefusesDirectoriesAndMissingFiles) {
  EXPECT_FALSE(resolve_file_under(root_, "gt"));
  EXPECT_FALSE(resolve_file_under(root_, "gt/"));
  EXPECT_FALSE(resolve_file_under(root_, "nothing.cd"));
  EXPECT_EQ(resolve_file_under(root_, "gt").status().message(), "not a regular file");
  EXPECT_EQ(resolve_file_under(root_, "out.txt").status().message(),
            "resolves outside the run folder");
}

TEST(ContentTypeFor, KnowsTheRunFormats) {
  EXPECT_EQ(content_type_for("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("app.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("map.cd"), "text/plain; charset=us-ascii");
  EXPECT_EQ(content_type_for("MAP.PGM"), "image/x-portable-graymap");
  EXPECT_EQ(content_type_for("map.yaml"), "application/yaml");
  EXPECT_EQ(content_type_for("summary.json"), "application/json");
  EXPECT_EQ(content_type_for("map.png"), "image/png");
  EXPECT_EQ(content_type_for("core"), "application/octet-stream");
}

TEST(IsLoopbackAddress, AcceptsOnlyTheLoopback) {
  for (const char* a : {"127.0.0.1", "127.1.2.3", "::1", "localhost", "::ffff:127.0.0.1"}) {
    EXPECT_TRUE(is_loopback_address(a)) << a;
  }
  for (const char* a : {"0.0.0.0", "::", "192.168.1.10", "10.0.0.1", "128.0.0.1", "example.com",
                        "", "127.0.0.1.5"}) {
    EXPECT_FALSE(is_loopback_address(a)) << a;
  }
}

TEST(IsLoopbackHostHeader, ParsesPortsAndBrackets) {
  for (const char* h : {"127.0.0.1:8080", "127.0.0.1", "localhost:9", "LOCALHOST", "[::1]:80",
                        "[::1]"}) {
    EXPECT_TRUE(is_loopback_host_header(h)) << h;
  }
  for (const char* h : {"evil.example:8080", "", "[::1", "::1", "192.168.0.2:80",
                        "[::1]x", "localhost.evil.example"}) {
    EXPECT_FALSE(is_loopback_host_header(h)) << h;
  }
}

}  // namespace
}  // namespace stereomap::viewer
