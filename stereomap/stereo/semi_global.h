#pragma once
// Semi-global matching (Hirschmüller, "Accurate and Efficient Stereo Processing by Semi-Global
// Matching and Mutual Information", CVPR 2005; PAMI 30(2), 2008) with a census matching cost
// (Zabih & Woodfill 1994), as the real-time CPU implementations do (Spangenberg et al., "Large
// Scale Semi-Global Matching on the CPU", IV 2014). Most users want stereo::create_matcher with
// MatcherKind::kSemiGlobal; this header exposes the building blocks so that tests can check
// each one against the plain reference in semi_global_reference.h.

#include <cstdint>
#include <functional>
#include <memory>
#include <string_view>
#include <opencv2/core.hpp>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/stereo/matcher.h"

namespace stereomap::stereo {

/// The census cost of a pixel pair when the search position falls outside the right image (or
/// above D): larger than any real cost, so such a disparity never wins.
inline constexpr std::uint8_t kSgmInvalidCost = 255;

/// The hand-written vector kernels the matcher may use, from none to all; each level adds to the
/// one before, and all give the same disparities bit for bit (the tests check it).
enum class SgmKernels {
  kPortable,  ///< plain C++ loops, which the compiler vectorises where it can (AVX2 clones)
  kAvx2,      ///< + the path steps written with AVX2 intrinsics
  kAvx512,    ///< + the census costs with AVX-512 VPOPCNTDQ (a vector popcount), the path
              ///<   steps 32 levels a 512-bit vector (AVX-512BW)
};
/// The best level this processor runs (kPortable off x86-64).
SgmKernels sgm_supported_kernels();
std::string_view to_string(SgmKernels kernels);

/// Side lengths of a census window.
struct CensusShape {
  int width = 9;
  int height = 7;
};
CensusShape census_shape(CensusWindow window);

/// The census transform of `image` (Zabih & Woodfill): one bit per window pixel other than the
/// centre, set where that pixel is darker than the centre, row by row from the window's top
/// left. Pixels outside the image repeat the nearest border pixel. `out` has the image's size.
/// `kernels` as SemiGlobal::use_kernels (the result does not depend on it).
void census_transform(GrayView image, CensusWindow window, ImageView<std::uint64_t> out,
                      SgmKernels kernels);

/// The path penalty for a disparity jump of more than one level between neighbours p and q of
/// a path: `p2` where the images are flat, and with kIntensity p2 / |I(p) − I(q)| where they
/// step (an intensity edge often is a depth edge), never below p1.
inline int sgm_jump_penalty(int p1, int p2, P2Adaptation mode, int intensity_step) {
  if (mode == P2Adaptation::kConstant || intensity_step <= 1) return p2;
  const int adapted = p2 / intensity_step;
  return adapted > p1 ? adapted : p1;
}

/// Fills each row's runs of missing pixels (0) that lie between two estimates, or between one
/// estimate and the row's end, with the smaller (the farther) of the estimates at their ends:
/// a textureless stretch usually belongs to the background of its borders (Hirschmüller 2008,
/// §3.6). Runs wider than `max_width` pixels are left alone unless `max_width` is 0. Where
/// `filled` is given (same size) it is set to 1 on each filled pixel and 0 elsewhere. Returns the
/// number of pixels filled. Works on any disparity image type.
template <typename T>
long fill_missing_background(ImageView<T> disparity, int max_width,
                             ImageView<std::uint8_t> filled = {});


/// Scratch memory of remove_speckles, kept from call to call.
struct SpeckleScratch {
  std::vector<std::int32_t> labels;  ///< per pixel: its provisional region in its half, 0 = none
  /// Per half of the image, per provisional region: the one it joined (≤ itself), and its
  /// pixels. After the call the second half's are appended to the first's, and size[0] says per
  /// label 1 where its region went.
  std::vector<std::int32_t> parent[2], size[2];
};

/// Runs fn(0) and fn(1), one after the other or at once (on two threads).
using RunBoth = std::function<void(const std::function<void(int)>&)>;

/// Sets to 0 each region of at most `max_size` pixels. Regions are 4-connected: two neighbouring
/// estimates (≠ 0) belong to one where they differ by at most `max_diff`. The same pixels as
/// OpenCV's cv::filterSpeckles with newVal 0 (tested), by one labelling pass with union–find
/// (Wu, Otoo & Suzuki's two-pass scheme) rather than a flood fill per region. The upper and the
/// lower half of the rows are labelled, and later cleared, each on its own (by `both`, in turn
/// when it is empty), and their regions joined across the seam in between. Bytes of scratch: at
/// most 16 per pixel. Returns the number of pixels cleared.
long remove_speckles(ImageView<std::uint16_t> disparity, int max_size, int max_diff,
                     SpeckleScratch& scratch, const RunBoth& both = {});


/// The semi-global matcher's stages with its scratch memory, sized on the first image and reused
/// while the size and options stay the same. Inputs are assumed checked (Matcher does that).
class SemiGlobal {
 public:
  /// `options` must have passed validate().
  SemiGlobal(int max_disparity, const SemiGlobalOptions& options);
  ~SemiGlobal();
  SemiGlobal(const SemiGlobal&) = delete;
  SemiGlobal& operator=(const SemiGlobal&) = delete;

  /// Matches a rectified pair and writes disparity × 16 per pixel (0 = no estimate), with the
  /// sub-pixel, left–right, median, speckle and fill steps that the options ask for.
  void compute(GrayView left, GrayView right, ImageView<std::uint16_t> out);

  /// Uses at most `kernels` (and at most what the processor runs); the default is the best
  /// supported. For tests and benchmarks: the output does not depend on it.
  void use_kernels(SgmKernels kernels);
  [[nodiscard]] SgmKernels kernels() const { return kernels_; }

  /// 1 where the last compute() filled a pixel rather than measured it, else 0.
  [[nodiscard]] ConstDisparityView filled() const { return filled_.view(); }

  /// How many image rows each band of the aggregation holds for an image of this size (the
  /// whole height when the working memory allows): vertical and diagonal paths of a band start
  /// `band_overlap_rows` above and below it.
  [[nodiscard]] int band_rows(int width, int height) const;
  /// Bytes of working memory that compute() holds for an image of this size.
  [[nodiscard]] std::size_t working_bytes(int width, int height) const;
  /// Bytes of scratch memory held now (every buffer's capacity): what working_bytes bounds.
  [[nodiscard]] std::size_t held_bytes() const;

 private:
  struct Worker;
  class Team;
  void prepare(int width, int height);

  int max_disparity_;
  SemiGlobalOptions options_;
  int threads_ = 1;
  SgmKernels kernels_;
  std::unique_ptr<Team> team_;  // the threads besides the caller's, kept from frame to frame
  int width_ = 0;
  int height_ = 0;
  Disparity filled_;
  std::vector<std::unique_ptr<Worker>> workers_;
  cv::Mat smoothed_left_;
  cv::Mat smoothed_right_;
  cv::Mat median_;
  SpeckleScratch speckles_;
};

}  // namespace stereomap::stereo
