#include "stereomap/io/map_export.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "stereomap/core/number_text.h"
#include "stereomap/io/images.h"

namespace stereomap::io {

namespace {

using mapping::CellBox;
using mapping::CellIndex;

// An empty grid still exports a valid (one unknown cell) map, so a run that saw nothing leaves
// a readable map.pgm rather than an error.
CellBox non_empty(const CellBox& box) { return box.empty() ? CellBox{0, 0, 0, 0} : box; }

RosMap blank_map(const CellBox& box, double resolution_mm) {
  RosMap m;
  m.cells = Image<std::uint8_t>(box.width(), box.height(), kPgmUnknown);
  m.resolution_m = resolution_mm / 1000.0;
  m.origin_x_m = box.min_x * resolution_mm / 1000.0;
  m.origin_y_m = box.min_y * resolution_mm / 1000.0;
  return m;
}

template <typename Grid>
RosMap log_odds_to_ros_map(const Grid& grid, const CellBox& requested) {
  const CellBox box = non_empty(requested);
  RosMap m = blank_map(box, grid.geometry().resolution_mm);
  Image<float> l(box.width(), box.height());
  grid.copy_log_odds(box, l.view());
  for (int y = 0; y < box.height(); ++y) {
    const float* src = l.row(y);
    std::uint8_t* dst = m.cells.row(y);
    for (int x = 0; x < box.width(); ++x) {
      if (std::isnan(src[x])) continue;
      const double p = mapping::inverse_logit(src[x]);
      dst[x] = p > m.occupied_thresh ? kPgmOccupied : p < m.free_thresh ? kPgmFree : kPgmUnknown;
    }
  }
  return m;
}

enum class Trinary { kOccupied, kFree, kUnknown };

// map_server's trinary reading of a pixel with negate 0.
Trinary classify(std::uint8_t v, const RosMap& map) {
  const double p = (255.0 - v) / 255.0;
  if (p > map.occupied_thresh) return Trinary::kOccupied;
  if (p < map.free_thresh) return Trinary::kFree;
  return Trinary::kUnknown;
}

template <typename Grid>
Status add_log_odds_map(const RosMap& map, const std::string& name, Grid& grid) {
  auto box = ros_map_cells(map, grid.geometry().resolution_mm, name);
  if (!box) return box.status();
  const double hi = mapping::logit(grid.options().max_probability);
  const double lo = mapping::logit(grid.options().min_probability);
  for (int y = 0; y < map.cells.height(); ++y) {
    const std::uint8_t* row = map.cells.row(y);
    for (int x = 0; x < map.cells.width(); ++x) {
      const Trinary t = classify(row[x], map);
      if (t == Trinary::kUnknown) continue;
      const CellIndex c{box->min_x + x, box->min_y + y};
      const float l = grid.log_odds(c);
      grid.set_log_odds(c, (std::isnan(l) ? 0.0 : l) + (t == Trinary::kOccupied ? hi : lo));
    }
  }
  return Status::ok();
}

}  // namespace

RosMap occupancy_to_ros_map(const mapping::OccupancyGrid& grid, const CellBox& box) {
  return log_odds_to_ros_map(grid, box);
}

RosMap sonar_to_ros_map(const mapping::SonarGrid& grid, const CellBox& box) {
  return log_odds_to_ros_map(grid, box);
}

RosMap detections_to_ros_map(const mapping::DetectionGrid& grid, const CellBox& requested) {
  const CellBox box = non_empty(requested);
  RosMap m = blank_map(box, grid.geometry().resolution_mm);
  Image<std::uint32_t> hits(box.width(), box.height());
  grid.copy_hits(box, hits.view());
  for (int y = 0; y < box.height(); ++y) {
    const std::uint32_t* src = hits.row(y);
    std::uint8_t* dst = m.cells.row(y);
    for (int x = 0; x < box.width(); ++x) {
      if (src[x] > 0) dst[x] = kPgmOccupied;
    }
  }
  return m;
}

Expected<CellBox> ros_map_cells(const RosMap& map, double resolution_mm, const std::string& name) {
  if (map.cells.empty()) return Status::error(name + ": map is empty");
  const double res_mm = map.resolution_m * 1000.0;
  if (!(std::abs(res_mm - resolution_mm) <= 1e-6 * resolution_mm)) {
    return Status::error(name + ": resolution " + number_text(map.resolution_m) + " m differs from " +
                         number_text(resolution_mm / 1000.0) + " m of the merged map");
  }
  if (std::abs(map.origin_yaw_rad) > 1e-9) {
    return Status::error(name + ": origin yaw " + number_text(map.origin_yaw_rad) +
                         " is not supported (must be 0)");
  }
  const double ox = map.origin_x_m * 1000.0 / resolution_mm;
  const double oy = map.origin_y_m * 1000.0 / resolution_mm;
  const double rx = std::round(ox), ry = std::round(oy);
  if (!(std::abs(ox - rx) <= 1e-3) || !(std::abs(oy - ry) <= 1e-3) ||
      !(std::abs(rx) <= mapping::kMaxCellIndex) || !(std::abs(ry) <= mapping::kMaxCellIndex)) {
    return Status::error(name + ": origin [" + number_text(map.origin_x_m) + ", " +
                         number_text(map.origin_y_m) + "] is not on the world cell grid of " +
                         number_text(resolution_mm) + " mm cells");
  }
  const int x0 = static_cast<int>(rx), y0 = static_cast<int>(ry);
  return CellBox{x0, y0, x0 + map.cells.width() - 1, y0 + map.cells.height() - 1};
}

Status add_ros_map(const RosMap& map, const std::string& name, mapping::OccupancyGrid& grid) {
  return add_log_odds_map(map, name, grid);
}

Status add_ros_map(const RosMap& map, const std::string& name, mapping::SonarGrid& grid) {
  return add_log_odds_map(map, name, grid);
}

Status add_ros_map(const RosMap& map, const std::string& name, mapping::DetectionGrid& grid) {
  auto box = ros_map_cells(map, grid.geometry().resolution_mm, name);
  if (!box) return box.status();
  for (int y = 0; y < map.cells.height(); ++y) {
    const std::uint8_t* row = map.cells.row(y);
    for (int x = 0; x < map.cells.width(); ++x) {
      if (classify(row[x], map) != Trinary::kOccupied) continue;
      const CellIndex c{box->min_x + x, box->min_y + y};
      grid.set_hits(c, grid.hits(c) + 1);
    }
  }
  return Status::ok();
}

Status validate(const MapPngOptions& o) {
  if (o.pixels_per_cell < 1 || o.pixels_per_cell > 32) {
    return Status::error("png.pixels_per_cell = " + std::to_string(o.pixels_per_cell) +
                         ": must be in [1, 32]");
  }
  if (o.max_side_px < 100 || o.max_side_px > 20000) {
    return Status::error("png.max_side_px = " + std::to_string(o.max_side_px) +
                         ": must be in [100, 20000]");
  }
  if (o.margin_cells < 0 || o.margin_cells > 1000) {
    return Status::error("png.margin_cells = " + std::to_string(o.margin_cells) +
                         ": must be in [0, 1000]");
  }
  return Status::ok();
}

Expected<cv::Mat> render_map(const MapPicture& pic, double res, const MapPngOptions& opt) {
  STEREOMAP_RETURN_IF_ERROR(validate(opt));
  STEREOMAP_RETURN_IF_ERROR(validate(mapping::GridGeometry{res}));
  const mapping::GridGeometry geo{res};
  CellBox box = pic.box;
  if (box.empty()) {
    if (pic.overlay) box = box.united(pic.overlay->bounds());
    if (pic.detections) box = box.united(pic.detections->bounds());
    for (const auto& path : pic.robot_paths)
      for (Point2 p : path) box.extend(geo.cell_of(p));
    box = box.grown(opt.margin_cells);
    if (box.empty()) box = CellBox{0, 0, 0, 0}.grown(std::max(1, opt.margin_cells));
  }
  // The plot spans whole metres, so that the metre grid lines frame it.
  const double x0 = std::floor(box.min_x * res / 1000.0) * 1000.0;
  const double y0 = std::floor(box.min_y * res / 1000.0) * 1000.0;
  const double x1 = std::max(x0 + 1000.0, std::ceil((box.max_x + 1) * res / 1000.0) * 1000.0);
  const double y1 = std::max(y0 + 1000.0, std::ceil((box.max_y + 1) * res / 1000.0) * 1000.0);
  double scale = opt.pixels_per_cell / res;  // pixels per mm
  scale = std::min(scale, opt.max_side_px / std::max(x1 - x0, y1 - y0));
  const int plot_w = std::max(1, static_cast<int>(std::lround((x1 - x0) * scale)));
  const int plot_h = std::max(1, static_cast<int>(std::lround((y1 - y0) * scale)));
  constexpr int kLeft = 52, kRight = 16, kTop = 26, kBottom = 42;
  cv::Mat img(plot_h + kTop + kBottom, plot_w + kLeft + kRight, CV_8UC3,
              cv::Scalar(255, 255, 255));
  auto px = [&](double x_mm) { return kLeft + static_cast<int>(std::floor((x_mm - x0) * scale)); };
  auto py = [&](double y_mm) { return kTop + static_cast<int>(std::floor((y1 - y_mm) * scale)); };
  // Cell (cx, cy) as a pixel rectangle at least one pixel wide.
  auto cell_rect = [&](int cx, int cy) {
    const int l = px(cx * res), r = std::max(l + 1, px((cx + 1) * res));
    const int t = py((cy + 1) * res), b = std::max(t + 1, py(cy * res));
    return cv::Rect(l, t, r - l, b - t);
  };
  const cv::Rect plot(kLeft, kTop, plot_w, plot_h);

  if (pic.overlay) {
    Image<float> l(box.width(), box.height());
    pic.overlay->copy_log_odds(box, l.view());
    for (int y = 0; y < box.height(); ++y) {
      const float* row = l.row(y);
      for (int x = 0; x < box.width(); ++x) {
        if (std::isnan(row[x])) continue;
        // Free cells light grey, occupied dark grey: the thesis's white page stays readable.
        const double p = mapping::inverse_logit(row[x]);
        const int grey = static_cast<int>(std::lround(245.0 - 165.0 * p));
        cv::rectangle(img, cell_rect(box.min_x + x, box.min_y + y) & plot,
                      cv::Scalar(grey, grey, grey), cv::FILLED);
      }
    }
  }
  const cv::Scalar grid_colour(190, 190, 190);
  for (double x = x0; x <= x1 + 1e-6; x += 1000.0) {
    const int c = std::min(px(x), kLeft + plot_w - 1);
    cv::line(img, {c, kTop}, {c, kTop + plot_h - 1}, grid_colour, 1);
  }
  for (double y = y0; y <= y1 + 1e-6; y += 1000.0) {
    const int r = std::min(py(y), kTop + plot_h - 1);
    cv::line(img, {kLeft, r}, {kLeft + plot_w - 1, r}, grid_colour, 1);
  }
  if (pic.detections) {
    Image<std::uint32_t> hits(box.width(), box.height());
    pic.detections->copy_hits(box, hits.view());
    for (int y = 0; y < box.height(); ++y) {
      const std::uint32_t* row = hits.row(y);
      for (int x = 0; x < box.width(); ++x) {
        if (row[x] == 0) continue;
        cv::rectangle(img, cell_rect(box.min_x + x, box.min_y + y) & plot, cv::Scalar(0, 0, 0),
                      cv::FILLED);
      }
    }
  }
  const cv::Scalar blue(255, 0, 0);
  for (const auto& path : pic.robot_paths) {
    std::vector<cv::Point> pts;
    pts.reserve(path.size());
    for (Point2 p : path) pts.emplace_back(px(p.x), py(p.y));
    if (pts.size() > 1) cv::polylines(img, pts, false, blue, 1, cv::LINE_8);
    for (const cv::Point& p : pts) cv::circle(img, p, 2, blue, cv::FILLED);
  }
  // Frame, ticks and labels in hundreds of mm (a metre is "10"), as in the thesis's figures.
  cv::rectangle(img, plot, cv::Scalar(0, 0, 0), 1);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double fs = 0.4;
  const double metres_px = 1000.0 * scale;
  const int every = std::max(1, static_cast<int>(std::ceil(32.0 / metres_px)));
  auto label = [](double mm) { return std::to_string(static_cast<long>(std::lround(mm / 100.0))); };
  int baseline = 0;
  for (double x = x0; x <= x1 + 1e-6; x += 1000.0 * every) {
    const std::string t = label(x);
    const cv::Size s = cv::getTextSize(t, font, fs, 1, &baseline);
    cv::putText(img, t, {px(x) - s.width / 2, kTop + plot_h + 4 + s.height}, font, fs,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (double y = y0; y <= y1 + 1e-6; y += 1000.0 * every) {
    const std::string t = label(y);
    const cv::Size s = cv::getTextSize(t, font, fs, 1, &baseline);
    cv::putText(img, t, {kLeft - 4 - s.width, py(y) + s.height / 2}, font, fs,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const std::string xcap = "x (hundreds of mm)";
  const cv::Size xs = cv::getTextSize(xcap, font, fs, 1, &baseline);
  cv::putText(img, xcap, {kLeft + (plot_w - xs.width) / 2, kTop + plot_h + 34}, font, fs,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "y (hundreds of mm)", {4, kTop - 10}, font, fs, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  return img;
}

Status write_map_png(const std::filesystem::path& path, const MapPicture& picture,
                     double resolution_mm, const MapPngOptions& options) {
  auto img = render_map(picture, resolution_mm, options);
  if (!img) return img.status().with_context(path.string());
  return write_image(path, *img);
}

}  // namespace stereomap::io
