// Uses the installed library: a configuration from YAML text, and the sgm matcher on a random
// texture shifted by 7 pixels, which it must find. Prints "consumer: d = 7" and exits 0.
#include <cstdio>
#include <random>

#include "stereomap/core/image.h"
#include "stereomap/pipeline/config.h"
#include "stereomap/stereo/matcher.h"

int main() {
  using namespace stereomap;
  auto config = pipeline::parse_config("preset: default\n", "inline");
  if (!config) {
    std::fprintf(stderr, "consumer: %s\n", config.status().message().c_str());
    return 1;
  }
  constexpr int kWidth = 160, kHeight = 60, kShift = 7;
  Image<std::uint8_t> left(kWidth, kHeight), right(kWidth, kHeight), disparity(kWidth, kHeight);
  std::mt19937 rng(3);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) right.view()(x, y) = static_cast<std::uint8_t>(rng());
    for (int x = 0; x < kWidth; ++x) {
      left.view()(x, y) = right.view()(x >= kShift ? x - kShift : 0, y);
    }
  }
  stereo::MatcherOptions options;
  options.kind = stereo::MatcherKind::kSemiGlobal;
  options.max_disparity = 16;
  auto matcher = stereo::create_matcher(options);
  if (!matcher) {
    std::fprintf(stderr, "consumer: %s\n", matcher.status().message().c_str());
    return 1;
  }
  const Status st = (*matcher)->compute(left.view(), right.view(), disparity.view());
  if (!st) {
    std::fprintf(stderr, "consumer: %s\n", st.message().c_str());
    return 1;
  }
  const int d = disparity.view()(kWidth / 2, kHeight / 2);
  std::printf("consumer: d = %d\n", d);
  return d == kShift ? 0 : 1;
}
