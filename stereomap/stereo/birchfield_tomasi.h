#pragma once
// Birchfield & Tomasi, "Depth Discontinuities by Pixel-to-Pixel Stereo" (ICCV 1998), with the
// semantics of OpenCV 1.x's cvFindStereoCorrespondence(CV_DISPARITY_BIRCHFIELD), on which the
// thesis tuned its parameters: a per-row dynamic programme over (x, d) cells with one match and
// two unit occlusion moves, occlusions gated by intensity variation, then a propagation of
// reliable runs between rows. Most users want stereo::create_matcher (matcher.h); this header
// exposes the stages and the building blocks so that tests can check each one.

#include <cstdint>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/stereo/matcher.h"

namespace stereomap::stereo {

/// An occlusion move needs at least this intensity range over three pixels (OpenCV 1.x's value).
inline constexpr int kBtVariationThreshold = 5;

/// For each pixel k of a row: the smallest and largest of row[k] and the two half-way values
/// (row[k−1] + row[k]) / 2 and (row[k] + row[k+1]) / 2, halves rounded down. At the row ends the
/// missing neighbour is the pixel itself. `lo` and `hi` hold `width` values.
void bt_interpolated_range(const std::uint8_t* row, int width, std::uint8_t* lo, std::uint8_t* hi);

/// The sampling-insensitive dissimilarity of left pixel x and right pixel x − d (0 ≤ d ≤ x), in
/// intensity levels: max(0, L(x) − Rmax(x−d), Rmin(x−d) − L(x)); in symmetric mode the smaller
/// of that and the same with the roles of the rows swapped. Plain and slow: for tests.
int bt_dissimilarity(const std::uint8_t* left_row, const std::uint8_t* right_row, int width, int x,
                     int d, DissimilarityMode mode);

/// The occlusion gates of one row, 1 = open. `left_varies[x]`: the three left pixels before x
/// (x−3..x−1) span at least kBtVariationThreshold; it gates the move (x, d+1) → (x, d) and is
/// the barrier of the propagation along rows. `right_varies[k]`: the three right pixels after k
/// (k+1..k+3) do; it gates the move (x−1, d−1) → (x, d) with k = x − d. Near the row ends, where
/// a window would leave the image, `right_varies` is open for k ≤ 2 (the path must climb from
/// d = 0 at the left edge) and `left_varies` is open for x ≥ width − 3; the other flag is closed.
void bt_variation_flags(const std::uint8_t* left_row, const std::uint8_t* right_row, int width,
                        std::uint8_t* left_varies, std::uint8_t* right_varies);

/// The Birchfield–Tomasi matcher's stages, with scratch memory sized on the first image and
/// reused while the size and D stay the same. Inputs are assumed checked (Matcher does that).
class BirchfieldTomasi {
 public:
  /// `options` must have passed validate(); 1 ≤ max_disparity ≤ 255.
  BirchfieldTomasi(int max_disparity, const BirchfieldTomasiOptions& options);

  /// Both stages: match_rows, then refine unless post-processing is off.
  void compute(GrayView left, GrayView right, DisparityView out);

  /// The per-row dynamic programme and backtrack (no post-processing); width > D.
  void match_rows(GrayView left, GrayView right, DisparityView out);

  /// The post-processing between rows, in place: one-pixel vertical outliers are filled, then
  /// reliable runs propagate along columns (barrier: vertical intensity edges of `left`) and
  /// then along rows (barrier: left_varies of bt_variation_flags).
  void refine(GrayView left, DisparityView disparity);

 private:
  void prepare(int width, int height);
  void load_group(GrayView left, GrayView right, int y0);
  void run_group(int width);
  void backtrack_group(int y0, DisparityView out);

  int max_disparity_;
  BirchfieldTomasiOptions options_;
  int width_ = -1;
  int height_ = -1;

  // Rows are matched kLanes at a time, one row per SIMD lane, so all arrays below are
  // interleaved: element [i * kLanes + lane].
  std::vector<std::int32_t> left_;     // L(x)
  std::vector<std::int32_t> right_;    // R(k) (symmetric mode)
  std::vector<std::int32_t> left_lo_;  // Lmin(x), Lmax(x) (symmetric mode)
  std::vector<std::int32_t> left_hi_;
  std::vector<std::int32_t> right_lo_;  // Rmin(k), Rmax(k)
  std::vector<std::int32_t> right_hi_;
  std::vector<std::int32_t> left_gate_;   // -1 where left_varies, else 0
  std::vector<std::int32_t> right_gate_;  // -1 where right_varies, else 0
  std::vector<std::int32_t> column_a_;    // path costs of one column, d = -1 .. D + 1
  std::vector<std::int32_t> column_b_;
  std::vector<std::uint8_t> steps_;            // [x][d + 1][lane]: move that reached the cell
  const std::int32_t* last_column_ = nullptr;  // path costs at x = width - 1 after run_group
  std::vector<std::uint8_t> row_a_;            // one row of scratch values
  std::vector<std::uint8_t> row_b_;
  std::vector<std::uint8_t> row_c_;
  std::vector<std::uint8_t> row_d_;

  // Post-processing scratch.
  Image<std::uint8_t> vertical_edge_;
  Image<std::uint8_t> horizontal_barrier_;
  Image<std::uint16_t> run_;
  Image<std::uint16_t> run_before_;
  std::vector<std::uint8_t> fired_;
};

}  // namespace stereomap::stereo
