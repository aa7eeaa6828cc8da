#pragma once
// Test support: a gtest fixture with a fresh, empty folder per test under the system's temporary
// folder, named after the test so that parallel test binaries never share one.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

namespace stereomap::io::testing {

class TempDirTest : public ::testing::Test {
 protected:
  /// The folder is `prefix` followed by the test's name.
  explicit TempDirTest(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// A whole file's bytes.
  static std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace stereomap::io::testing
