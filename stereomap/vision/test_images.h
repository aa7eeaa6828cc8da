#pragma once
// Helpers of the vision tests: small images drawn as text, and seeded random images.

#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "stereomap/core/image.h"

namespace stereomap::vision::testing {

/// Parses rows of whitespace-separated levels ('.' is 0), one row per line; blank lines are
/// skipped. All rows must have the same length (checked by the caller's EXPECTs on size).
inline Disparity parse_levels(const std::string& text) {
  std::vector<std::vector<int>> rows;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream tokens(line);
    std::vector<int> row;
    std::string t;
    while (tokens >> t) row.push_back(t == "." ? 0 : std::stoi(t));
    if (!row.empty()) rows.push_back(row);
  }
  const int height = static_cast<int>(rows.size());
  const int width = height ? static_cast<int>(rows[0].size()) : 0;
  Disparity img(width, height, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width && x < static_cast<int>(rows[y].size()); ++x) {
      img(x, y) = static_cast<std::uint8_t>(rows[y][x]);
    }
  }
  return img;
}

/// The inverse of parse_levels, for readable failure messages.
inline std::string to_text(ConstDisparityView img) {
  std::ostringstream s;
  for (int y = 0; y < img.height(); ++y) {
    s << "\n";
    for (int x = 0; x < img.width(); ++x) {
      if (x) s << ' ';
      if (img(x, y) == 0) {
        s << '.';
      } else {
        s << int{img(x, y)};
      }
    }
  }
  return s.str();
}

/// A random disparity image that looks like a noisy matcher's: vertical runs of random length
/// (1..max_run_length) of a level that mostly repeats the pixel on the left, so there are
/// objects, spikes and gaps of every size. Levels 0..max_level; zero with probability p_zero.
inline Disparity random_levels(int width, int height, int max_level, std::uint32_t seed,
                               int max_run_length = 12, double p_zero = 0.2) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(1, max_level);
  std::uniform_int_distribution<int> run(1, max_run_length);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Disparity img(width, height, 0);
  for (int x = 0; x < width; ++x) {
    int y = 0;
    while (y < height) {
      const int len = run(rng);
      int v = 0;
      if (u(rng) >= p_zero) {
        // Copying the left neighbour's level builds blobs wider than one column.
        v = (x > 0 && u(rng) < 0.6) ? img(x - 1, y) : level(rng);
      }
      for (int k = 0; k < len && y < height; ++k, ++y) img(x, y) = static_cast<std::uint8_t>(v);
    }
  }
  return img;
}

/// A copy of `img` inside a larger buffer with `pad` spare bytes per row, to exercise strides.
struct PaddedImage {
  std::vector<std::uint8_t> buffer;
  DisparityView view;
};
inline PaddedImage padded_copy(ConstDisparityView img, int pad, std::uint8_t filler = 0xEE) {
  PaddedImage p;
  const int stride = img.width() + pad;
  p.buffer.assign(static_cast<std::size_t>(stride) * static_cast<std::size_t>(img.height()) + 1,
                  filler);
  p.view = DisparityView(p.buffer.data(), img.width(), img.height(), stride);
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) p.view(x, y) = img(x, y);
  }
  return p;
}

/// The odd sizes random tests run on (width, height): degenerate, around the 64-column strip
/// width, and thesis-sized.
inline const std::vector<std::pair<int, int>>& odd_sizes() {
  static const std::vector<std::pair<int, int>> sizes = {
      {1, 1}, {1, 37}, {29, 1}, {3, 3}, {7, 5}, {63, 17}, {65, 33}, {129, 7}, {131, 67}, {321, 241}};
  return sizes;
}

}  // namespace stereomap::vision::testing
