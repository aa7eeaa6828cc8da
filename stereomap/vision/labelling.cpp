#include "stereomap/vision/labelling.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <limits>
#include <string>

#include "stereomap/vision/flag_scan.h"

namespace stereomap::vision {

namespace {

// Scanline stack flood fill (the method of fig. 3.7; Heckbert, "A Seed Fill Algorithm",
// Graphics Gems, 1990, in its simplest form). A stack entry is one pixel known to be unlabelled
// and at `level`; popping it fills the whole horizontal span through it and pushes one pixel per
// unlabelled span of the same level in the rows above and below. The stack holds at most a few
// entries per row of the object, so a 400×400 object costs a few kB, not a deep recursion.
template <typename T>
void fill_object(ImageView<const T> disparity, ImageView<const std::uint16_t> values,
                 ImageView<std::int32_t> labels, std::vector<PixelPoint>& stack,
                 LabelledObject& object) {
  const auto level = static_cast<T>(object.level);
  const std::int32_t id = object.label;
  const int width = disparity.width();
  const int height = disparity.height();
  // A pixel belongs to the fill when it is at `level` and not yet labelled; a labelled pixel at
  // `level` can only be this object's, since objects of one level are never 4-connected.
  auto open = [&](const T* d, const std::int32_t* l, int x) {
    return d[x] == level && l[x] == 0;
  };
  // Pushes one pixel for each run of open pixels in row y within columns [left, right].
  auto push_runs = [&](int y, int left, int right) {
    const T* d = disparity.row(y);
    const std::int32_t* l = labels.row(y);
    int x = left;
    while (x <= right) {
      while (x <= right && !open(d, l, x)) ++x;
      if (x > right) break;
      stack.push_back({x, y});
      while (x <= right && open(d, l, x)) ++x;
    }
  };

  stack.clear();
  stack.push_back(object.seed);
  while (!stack.empty()) {
    const PixelPoint p = stack.back();
    stack.pop_back();
    const T* d = disparity.row(p.y);
    std::int32_t* l = labels.row(p.y);
    if (l[p.x] != 0) continue;  // filled meanwhile through another entry of the same span
    int left = p.x;
    while (left > 0 && open(d, l, left - 1)) --left;
    int right = p.x;
    while (right + 1 < width && open(d, l, right + 1)) ++right;
    std::fill(l + left, l + right + 1, id);
    object.pixel_count += right - left + 1;
    if (!values.empty()) {
      const std::uint16_t* v = values.row(p.y);
      std::uint64_t sum = 0, squares = 0;
      for (int x = left; x <= right; ++x) {
        sum += v[x];
        squares += std::uint64_t{v[x]} * v[x];
      }
      object.value_sum += static_cast<double>(sum);
      object.value_squares += static_cast<double>(squares);
    }
    object.min_x = std::min(object.min_x, left);
    object.max_x = std::max(object.max_x, right);
    object.min_y = std::min(object.min_y, p.y);
    object.max_y = std::max(object.max_y, p.y);
    if (p.y > 0) push_runs(p.y - 1, left, right);
    if (p.y + 1 < height) push_runs(p.y + 1, left, right);
  }
}

template <typename T>
LabelStats label(const LabelOptions& options, ImageView<const T> disparity,
                 ImageView<const std::uint16_t> values, Labelling& out) {
  LabelStats stats;
  const int width = disparity.width();
  const int height = disparity.height();
  if (out.labels.width() == width && out.labels.height() == height) {
    out.labels.fill(0);
  } else {
    out.labels = Image<std::int32_t>(width, height, 0);  // zeroed once, not resized then filled
  }
  out.objects.clear();
  const auto min_level =
      static_cast<T>(std::clamp(options.min_level, 1, int{std::numeric_limits<T>::max()}));
  ImageView<std::int32_t> labels = out.labels.view();

  // One raster pass finds the seeds of all levels at once: objects of different levels never
  // share pixels, so this labels exactly what the thesis's one-pass-per-level loop labels, and
  // the objects are put in its order (level descending) afterwards. Per row, a vectorisable
  // loop marks the seed candidates of a chunk of columns (level >= min_level, 4 neighbours at
  // the same level); only marked pixels that no fill has reached yet start a fill.
  constexpr int kChunk = 64;
  std::array<std::uint8_t, kChunk> seed{};
  int candidates = 0;  // pixels at levels >= min_level
  int max_level = 0;
  for (int y = 0; y < height; ++y) {
    const T* d = disparity.row(y);
    unsigned row_count = 0;
    T row_max = 0;
    for (int x = 0; x < width; ++x) {
      row_count += d[x] >= min_level;
      row_max = std::max(row_max, d[x]);
    }
    candidates += static_cast<int>(row_count);
    max_level = std::max(max_level, static_cast<int>(row_max));
    if (y == 0 || y + 1 == height || row_count == 0) continue;
    const T* up = disparity.row(y - 1);
    const T* down = disparity.row(y + 1);
    const std::int32_t* l = labels.row(y);
    for (int x0 = 1; x0 + 1 < width; x0 += kChunk) {
      const int n = std::min(kChunk, width - 1 - x0);
      const T* c = d + x0;
      const std::int32_t* lc = l + x0;
      unsigned any = 0;
      for (int i = 0; i < n; ++i) {
        const T v = c[i];
        // Pixels already filled (the interior of objects found above) are left out here, in the
        // vector loop, rather than one by one below.
        seed[i] = static_cast<std::uint8_t>((v >= min_level) & (c[i - 1] == v) & (c[i + 1] == v) &
                                            (up[x0 + i] == v) & (down[x0 + i] == v) &
                                            (lc[i] == 0));
        any |= seed[i];
      }
      if (any == 0) continue;
      detail::for_each_flag(seed.data(), n, [&](int i) {
        const int x = x0 + i;
        if (l[x] != 0) return;  // filled by a seed found earlier in this chunk
        LabelledObject object;
        object.label = static_cast<std::int32_t>(out.objects.size() + 1);
        object.level = d[x];
        object.min_x = object.max_x = x;
        object.min_y = object.max_y = y;
        object.seed = {x, y};
        fill_object(disparity, values, labels, out.fill_stack, object);
        stats.pixels_labelled += object.pixel_count;
        out.objects.push_back(object);
      });
    }
  }
  stats.max_level = max_level;
  std::stable_sort(out.objects.begin(), out.objects.end(),
                   [](const LabelledObject& a, const LabelledObject& b) { return a.level > b.level; });
  stats.objects = static_cast<int>(out.objects.size());
  stats.pixels_unlabelled = candidates - stats.pixels_labelled;
  stats.levels_examined = max_level >= min_level ? max_level - min_level + 1 : 0;
  return stats;
}

}  // namespace

Status validate(const LabelOptions& options) {
  if (options.min_level < 1 || options.min_level > 255) {
    return Status::error("labels.min_level = " + std::to_string(options.min_level) +
                         ": must be in [1, 255]");
  }
  return Status::ok();
}

LabelStats label_objects(const LabelOptions& options, ConstDisparityView disparity,
                         Labelling& out) {
  return label(options, disparity, {}, out);
}

LabelStats label_objects(const LabelOptions& options, ImageView<const std::uint16_t> bins,
                         Labelling& out) {
  return label(options, bins, {}, out);
}

LabelStats label_objects(const LabelOptions& options, ImageView<const std::uint16_t> bins,
                         ImageView<const std::uint16_t> values, Labelling& out) {
  assert(values.width() == bins.width() && values.height() == bins.height());
  return label(options, bins, values, out);
}

}  // namespace stereomap::vision
