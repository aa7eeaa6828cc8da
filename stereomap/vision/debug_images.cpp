#include "stereomap/vision/debug_images.h"

#include <algorithm>
#include <cassert>
#include <cstdint>

#include <opencv2/imgproc.hpp>

namespace stereomap::vision {

namespace {

// A colour per label that neighbouring labels do not share: the label is hashed (Knuth's
// multiplicative constant) and each channel kept in [64, 255] so that no object looks empty.
cv::Vec3b label_colour(std::int32_t label) {
  const std::uint32_t h = static_cast<std::uint32_t>(label) * 2654435761u;
  auto channel = [](std::uint32_t byte) { return static_cast<std::uint8_t>(64 + byte % 192); };
  return {channel(h & 0xFF), channel((h >> 8) & 0xFF), channel((h >> 16) & 0xFF)};
}

}  // namespace

cv::Mat render_levels(ConstDisparityView disparity, int max_disparity) {
  cv::Mat out(disparity.height(), disparity.width(), CV_8UC1);
  const int d = std::max(1, max_disparity);
  for (int y = 0; y < disparity.height(); ++y) {
    const std::uint8_t* s = disparity.row(y);
    auto* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < disparity.width(); ++x) {
      o[x] = static_cast<std::uint8_t>(std::min(255, s[x] * 255 / d));
    }
  }
  return out;
}

cv::Mat render_changes(ConstDisparityView before, ConstDisparityView after) {
  assert(before.width() == after.width() && before.height() == after.height());
  cv::Mat out(before.height(), before.width(), CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Vec3b erased(0, 0, 255), set(0, 200, 0), kept(70, 70, 70);
  for (int y = 0; y < before.height(); ++y) {
    const std::uint8_t* b = before.row(y);
    const std::uint8_t* a = after.row(y);
    auto* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < before.width(); ++x) {
      if (a[x] != b[x]) {
        o[x] = a[x] == 0 ? erased : set;
      } else if (a[x] != 0) {
        o[x] = kept;
      }
    }
  }
  return out;
}

cv::Mat render_objects(const Labelling& labelling, std::span<const Plane> planes,
                       PlaneOutline outline) {
  const auto& labels = labelling.labels;
  cv::Mat out(labels.height(), labels.width(), CV_8UC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < labels.height(); ++y) {
    const std::int32_t* l = labels.row(y);
    auto* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < labels.width(); ++x) {
      if (l[x] != 0) o[x] = label_colour(l[x]);
    }
  }
  for (const Plane& p : planes) {
    if (outline == PlaneOutline::kRectangle) {
      cv::rectangle(out, cv::Point(p.min_x, p.min_y), cv::Point(p.max_x, p.max_y),
                    cv::Scalar(255, 255, 255), 1);
    } else if (!p.hull.empty()) {
      std::vector<cv::Point> hull;
      hull.reserve(p.hull.size());
      for (const PixelPoint& q : p.hull) hull.emplace_back(q.x, q.y);
      cv::polylines(out, hull, /*isClosed=*/true, cv::Scalar(0, 255, 255), 1);
    }
  }
  return out;
}

std::vector<DebugImage> render_debug_images(const VisionResult& result, int max_disparity) {
  std::vector<DebugImage> images;
  if (result.intermediates) {
    const VisionIntermediates& im = *result.intermediates;
    images.push_back({"0_input", render_levels(im.input, max_disparity)});
    images.push_back({"1_floor", render_levels(im.after_floor, max_disparity)});
    images.push_back({"1_floor_removed", render_changes(im.input, im.after_floor)});
    images.push_back({"2_hss", render_levels(im.after_spikes, max_disparity)});
    images.push_back({"2_hss_removed", render_changes(im.after_floor, im.after_spikes)});
    images.push_back({"3_meld", render_levels(im.after_meld, max_disparity)});
    images.push_back({"3_meld_changed", render_changes(im.after_spikes, im.after_meld)});
  }
  images.push_back({"4_objects", render_objects(result.labelling, result.planes)});
  const bool any_hull = std::any_of(result.planes.begin(), result.planes.end(),
                                    [](const Plane& p) { return !p.hull.empty(); });
  if (any_hull) {
    images.push_back(
        {"5_hulls", render_objects(result.labelling, result.planes, PlaneOutline::kHull)});
  }
  return images;
}

}  // namespace stereomap::vision
