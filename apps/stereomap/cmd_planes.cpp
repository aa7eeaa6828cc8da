// `stereomap planes DISP.png`: the vision stages on one disparity image; prints the planes and
// each stage's statistics (table or JSON) and optionally writes the stages' pictures.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/stereomap/command.h"
#include "apps/stereomap/preset_option.h"
#include "stereomap/io/calib.h"
#include "stereomap/io/images.h"
#include "stereomap/vision/debug_images.h"
#include "stereomap/vision/vision_stages.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;
using namespace stereomap::vision;

struct PlanesArgs {
  std::string input;
  std::optional<int> max_disparity;
  std::string preset = "default";
  std::optional<int> hss;
  std::optional<int> mask;
  std::optional<int> meld;
  std::optional<int> variance;
  std::optional<int> min_pixels;
  bool no_floor = false;
  bool hull = false;
  bool json = false;
  std::string calib;
  std::string debug_dir;
};

// The disparity file as integer levels: io::read_disparity gives pixels (16-bit PNGs divided by
// 256, 8-bit images as they are), rounded here to the nearest level.
Expected<Disparity> read_levels(const std::string& path, std::optional<int> max_disparity,
                                int& max_level) {
  auto f = io::read_disparity(path);
  if (!f) return f.status();
  const cv::Mat& m = *f;
  Disparity out(m.cols, m.rows, 0);
  max_level = 0;
  for (int y = 0; y < m.rows; ++y) {
    const float* s = m.ptr<float>(y);
    for (int x = 0; x < m.cols; ++x) {
      const float v = s[x];
      const long level = std::lround(v);
      if (!std::isfinite(v) || v < 0 || level > 255) {
        std::ostringstream msg;
        msg << path << ": disparity " << v << " at (x " << x << ", y " << y
            << ") is not a level in [0, 255]";
        return Status::error(msg.str());
      }
      if (max_disparity && level > *max_disparity) {
        return Status::error(path + ": level " + std::to_string(level) + " at (x " +
                             std::to_string(x) + ", y " + std::to_string(y) +
                             ") exceeds --max-disparity " + std::to_string(*max_disparity));
      }
      out(x, y) = static_cast<std::uint8_t>(level);
      max_level = std::max(max_level, static_cast<int>(level));
    }
  }
  return out;
}

// The preset with the command line's overrides; each override is checked on its own so that
// the message names the option.
Expected<VisionOptions> resolve_options(const PlanesArgs& a) {
  // The thesis presets' stages are those `run --preset` uses. `default` is the stages' own
  // defaults on whole levels: the run's default preset works on sub-pixel depth bins with a
  // range mask in metres, which need a camera this command may not have.
  VisionOptions o;
  if (a.preset == "default") {
    o = *vision_preset("default");
  } else {
    auto run_preset = pipeline::preset(a.preset);
    if (!run_preset) return run_preset.status();
    o = run_preset->vision;
  }
  auto check = [](Status st, const char* option, int value) {
    return std::move(st).with_context(std::string(option) + " " + std::to_string(value));
  };
  if (a.hss) {
    o.spikes.max_run = *a.hss;
    STEREOMAP_RETURN_IF_ERROR(check(validate(o.spikes), "--hss", *a.hss));
  }
  if (a.mask) {
    o.meld.mask_level = *a.mask;
    o.labels.min_level = *a.mask;
    STEREOMAP_RETURN_IF_ERROR(check(validate(o.meld), "--mask", *a.mask));
  }
  if (a.meld) {
    o.meld.proximity_px = *a.meld;
    STEREOMAP_RETURN_IF_ERROR(check(validate(o.meld), "--meld", *a.meld));
  }
  if (a.variance) {
    o.meld.variance_levels = *a.variance;
    STEREOMAP_RETURN_IF_ERROR(check(validate(o.meld), "--variance", *a.variance));
  }
  if (a.min_pixels) {
    o.planes.min_pixels = *a.min_pixels;
    STEREOMAP_RETURN_IF_ERROR(check(validate(o.planes), "--min-pixels", *a.min_pixels));
  }
  if (a.hull) o.planes.shape = PlaneShape::kRectangleAndHull;
  if (a.no_floor) o.floor.mode = FloorMode::kOff;
  STEREOMAP_RETURN_IF_ERROR(validate(o));
  return o;
}

// The camera for floor removal, from --calib; empty when floor removal does not run.
Expected<std::optional<FloorGeometry>> floor_camera(const PlanesArgs& a, const VisionOptions& o,
                                                    const Disparity& img) {
  if (o.floor.mode == FloorMode::kOff || a.calib.empty()) return std::optional<FloorGeometry>{};
  auto calib = io::read_calibration(a.calib);
  if (!calib) return calib.status();
  if (!calib->mount) {
    return Status::error(a.calib + ": has no mount (camera height and tilt), which floor "
                         "removal needs; add one or pass --no-floor");
  }
  if (calib->image_width != img.width() || calib->image_height != img.height()) {
    return Status::error(a.input + ": is " + std::to_string(img.width()) + "x" +
                         std::to_string(img.height()) + ", but " + a.calib + " is for " +
                         std::to_string(calib->image_width) + "x" +
                         std::to_string(calib->image_height));
  }
  return std::optional<FloorGeometry>(FloorGeometry{calib->rig(), *calib->mount});
}

std::string floor_status(const PlanesArgs& a, const VisionOptions& o) {
  if (o.floor.mode == FloorMode::kOff) return a.no_floor ? "off (--no-floor)" : "off (preset)";
  if (a.calib.empty()) return "skipped (needs --calib)";
  return std::string(floor_mode_name(o.floor.mode));
}

nlohmann::json options_json(const VisionOptions& o) {
  return {
      {"floor",
       {{"mode", floor_mode_name(o.floor.mode)},
        {"tolerance_levels", o.floor.tolerance_levels},
        {"min_obstacle_height_mm", o.floor.min_obstacle_height_mm},
        {"ceiling_height_mm", o.floor.ceiling_height_mm}}},
      {"hss", {{"max_run", o.spikes.max_run}}},
      {"meld",
       {{"mask_level", o.meld.mask_level},
        {"proximity_px", o.meld.proximity_px},
        {"variance_levels", o.meld.variance_levels}}},
      {"labels", {{"min_level", o.labels.min_level}}},
      {"planes", {{"shape", plane_shape_name(o.planes.shape)}, {"min_pixels", o.planes.min_pixels}}},
  };
}

using StageTimes = std::array<double, std::size(kVisionStages)>;  // ms, by VisionStage

void print_json(const PlanesArgs& a, const VisionOptions& o, int max_disparity,
                const VisionResult& r, const StageTimes& ms) {
  const VisionStats& s = r.stats;
  const double pixels = static_cast<double>(s.width) * s.height;
  auto share = [&](int n) { return pixels > 0 ? 100.0 * n / pixels : 0.0; };
  nlohmann::json planes = nlohmann::json::array();
  for (const Plane& p : r.planes) {
    nlohmann::json hull = nlohmann::json::array();
    for (const PixelPoint& q : p.hull) hull.push_back({q.x, q.y});
    planes.push_back({{"level", p.level},
                      {"min_x", p.min_x},
                      {"max_x", p.max_x},
                      {"min_y", p.min_y},
                      {"max_y", p.max_y},
                      {"pixel_count", p.pixel_count},
                      {"hull", hull}});
  }
  auto time_of = [&](VisionStage st) { return ms[static_cast<std::size_t>(st)]; };
  nlohmann::json floor = {{"ran", s.floor.has_value()}, {"status", floor_status(a, o)}};
  if (s.floor) {
    floor["pixels_changed"] = s.floor->pixels_removed();
    floor["percent"] = share(s.floor->pixels_removed());
    floor["floor_pixels_removed"] = s.floor->floor_pixels_removed;
    floor["ceiling_pixels_removed"] = s.floor->ceiling_pixels_removed;
    floor["ms"] = time_of(VisionStage::kFloor);
  }
  nlohmann::json out = {
      {"input", a.input},
      {"width", s.width},
      {"height", s.height},
      {"max_disparity", max_disparity},
      {"preset", a.preset},
      {"options", options_json(o)},
      {"planes", planes},
      {"stages",
       {{"floor", floor},
        {"hss",
         {{"pixels_changed", s.spikes.pixels_erased},
          {"percent", share(s.spikes.pixels_erased)},
          {"runs_erased", s.spikes.runs_erased},
          {"ms", time_of(VisionStage::kSpikes)}}},
        {"meld",
         {{"pixels_changed", s.meld.pixels_changed()},
          {"percent", share(s.meld.pixels_changed())},
          {"pixels_masked", s.meld.pixels_masked},
          {"pixels_melded", s.meld.pixels_melded},
          {"gaps_filled", s.meld.gaps_filled},
          {"ms", time_of(VisionStage::kMeld)}}},
        {"labels",
         {{"objects", s.labels.objects},
          {"pixels_labelled", s.labels.pixels_labelled},
          {"pixels_unlabelled", s.labels.pixels_unlabelled},
          {"max_level", s.labels.max_level},
          {"levels_examined", s.labels.levels_examined},
          {"ms", time_of(VisionStage::kLabels)}}},
        {"planes",
         {{"planes", s.planes.planes},
          {"objects_dropped", s.planes.objects_dropped},
          {"hull_points", s.planes.hull_points},
          {"ms", time_of(VisionStage::kPlanes)}}}}},
  };
  std::cout << out.dump(2) << "\n";
}

void print_table(const PlanesArgs& a, const VisionOptions& o, int max_disparity,
                 const VisionResult& r, const StageTimes& ms) {
  const VisionStats& s = r.stats;
  const double pixels = static_cast<double>(s.width) * s.height;
  auto time_of = [&](VisionStage st) { return ms[static_cast<std::size_t>(st)]; };
  std::printf("%s: %dx%d, max disparity %d, preset %s\n", a.input.c_str(), s.width, s.height,
              max_disparity, a.preset.c_str());
  std::printf("\nplanes: %zu\n", r.planes.size());
  if (!r.planes.empty()) {
    std::printf("%4s %5s %5s %5s %5s %5s %7s  %s\n", "#", "level", "min_x", "max_x", "min_y",
                "max_y", "pixels", "hull");
  }
  int index = 0;
  for (const Plane& p : r.planes) {
    std::string hull;
    for (const PixelPoint& q : p.hull) {
      if (!hull.empty()) hull += ' ';
      hull += std::to_string(q.x);
      hull += ',';
      hull += std::to_string(q.y);
    }
    std::printf("%4d %5d %5d %5d %5d %5d %7d  %s\n", ++index, p.level, p.min_x, p.max_x, p.min_y,
                p.max_y, p.pixel_count, hull.empty() ? "-" : hull.c_str());
  }
  std::printf("\n%-7s %8s %7s %8s  %s\n", "stage", "changed", "%", "ms", "details");
  auto changed_row = [&](const char* name, int changed, double t, const std::string& details) {
    std::printf("%-7s %8d %7.2f %8.3f  %s\n", name, changed, pixels > 0 ? 100.0 * changed / pixels : 0.0,
                t, details.c_str());
  };
  if (s.floor) {
    changed_row("floor", s.floor->pixels_removed(), time_of(VisionStage::kFloor),
                "floor " + std::to_string(s.floor->floor_pixels_removed) + ", ceiling " +
                    std::to_string(s.floor->ceiling_pixels_removed) + " (" +
                    floor_status(a, o) + ")");
  } else {
    std::printf("%-7s %8s %7s %8s  %s\n", "floor", "-", "-", "-", floor_status(a, o).c_str());
  }
  changed_row("hss", s.spikes.pixels_erased, time_of(VisionStage::kSpikes),
              std::to_string(s.spikes.runs_erased) + " runs erased (s = " +
                  std::to_string(o.spikes.max_run) + ")");
  changed_row("meld", s.meld.pixels_changed(), time_of(VisionStage::kMeld),
              "masked " + std::to_string(s.meld.pixels_masked) + ", melded " +
                  std::to_string(s.meld.pixels_melded) + " in " +
                  std::to_string(s.meld.gaps_filled) + " gaps (m = " +
                  std::to_string(o.meld.mask_level) + ", p = " +
                  std::to_string(o.meld.proximity_px) + ", v = " +
                  std::to_string(o.meld.variance_levels) + ")");
  std::printf("%-7s %8s %7s %8.3f  %d objects, %d px labelled, %d px too thin, levels %d..%d\n",
              "labels", "-", "-", time_of(VisionStage::kLabels), s.labels.objects,
              s.labels.pixels_labelled, s.labels.pixels_unlabelled, o.labels.min_level,
              s.labels.max_level);
  std::printf("%-7s %8s %7s %8.3f  %d planes, %d dropped (< %d px), %d hull points\n", "planes",
              "-", "-", time_of(VisionStage::kPlanes), s.planes.planes, s.planes.objects_dropped,
              o.planes.min_pixels, s.planes.hull_points);
}

Status write_debug_images(const std::string& dir, const VisionResult& r, int max_disparity) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    return Status::error("--debug-dir " + dir + ": cannot create directory" +
                         (ec ? " (" + ec.message() + ")" : std::string()));
  }
  for (const DebugImage& d : render_debug_images(r, max_disparity)) {
    STEREOMAP_RETURN_IF_ERROR(io::write_image(fs::path(dir) / (d.name + ".png"), d.image));
  }
  return Status::ok();
}

Status run_planes(const PlanesArgs& a) {
  auto options = resolve_options(a);
  if (!options) return options.status();
  if (a.max_disparity && (*a.max_disparity < 1 || *a.max_disparity > 255)) {
    return Status::error("--max-disparity " + std::to_string(*a.max_disparity) +
                         ": must be in [1, 255]");
  }
  if (a.max_disparity && options->meld.mask_level > *a.max_disparity) {
    return Status::error("--mask " + std::to_string(options->meld.mask_level) +
                         ": above --max-disparity " + std::to_string(*a.max_disparity) +
                         ", so nothing would be kept");
  }
  int max_level = 0;
  auto img = read_levels(a.input, a.max_disparity, max_level);
  if (!img) return img.status();
  const int max_disparity = a.max_disparity.value_or(std::max(1, max_level));
  auto camera = floor_camera(a, *options, *img);
  if (!camera) return camera.status();
  auto stages = VisionStages::create(*options, *camera);
  if (!stages) return stages.status();

  // Stage times are taken here, around the stages, which read no clock themselves.
  StageTimes ms{};
  std::chrono::steady_clock::time_point begin;
  auto observer = [&](VisionStage stage, StageEvent event) {
    const auto now = std::chrono::steady_clock::now();
    if (event == StageEvent::kBegin) {
      begin = now;
    } else {
      ms[static_cast<std::size_t>(stage)] =
          std::chrono::duration<double, std::milli>(now - begin).count();
    }
  };
  VisionResult result;
  const KeepIntermediates keep =
      a.debug_dir.empty() ? KeepIntermediates::kNo : KeepIntermediates::kYes;
  STEREOMAP_RETURN_IF_ERROR(stages->run(img->view(), result, keep, observer));
  if (!a.debug_dir.empty()) {
    STEREOMAP_RETURN_IF_ERROR(write_debug_images(a.debug_dir, result, max_disparity));
  }
  if (a.json) {
    print_json(a, *options, max_disparity, result, ms);
  } else {
    print_table(a, *options, max_disparity, result, ms);
  }
  return Status::ok();
}

Runner setup_planes(CLI::App& sub) {
  auto a = std::make_shared<PlanesArgs>();
  sub.add_option("DISP", a->input,
                 "disparity image: 16-bit PNG (value = disparity x 256, as `disparity` writes) "
                 "or 8-bit raw levels")->type_name("FILE")
      ->required();
  sub.add_option("--max-disparity", a->max_disparity,
                 "D: the largest level allowed in the image [1, 255]; also scales the debug "
                 "pictures (default: the largest level present)");
  add_preset_option(sub, a->preset,
                    "stage settings by name: default (the thesis corridor's values with floor "
                    "removal on), thesis-corridor, thesis-lowlight, thesis-open-area (the "
                    "thesis's experiments, floor removal off)")
      ->capture_default_str();
  sub.add_option("--hss", a->hss, "s: erase vertical runs up to this many pixels [0, 254]");
  sub.add_option("--mask", a->mask, "m: keep levels >= m, label down to m [1, 255]");
  sub.add_option("--meld", a->meld, "p: fill vertical gaps up to this many pixels [0, 254]");
  sub.add_option("--variance", a->variance,
                 "v: largest level difference across a filled gap [0, 255]");
  sub.add_option("--min-pixels", a->min_pixels, "drop objects with fewer pixels [0, 2^31-1]");
  sub.add_flag("--hull", a->hull, "also compute each plane's convex hull");
  sub.add_flag("--no-floor", a->no_floor, "turn floor removal off");
  sub.add_option("--calib", a->calib,
                 "calib.yaml with a mount (camera height, tilt): enables floor removal")->type_name("FILE");
  sub.add_flag("--json", a->json, "print JSON instead of tables");
  sub.add_option("--debug-dir", a->debug_dir,
                 "write the stages' pictures (PNG) into this directory")->type_name("DIR");
  return [a] { return run_planes(*a); };
}

const CommandSpec kPlanes{
    "planes", "Find planar objects in a disparity image (floor removal, HSS, meld/mask, labels)",
    setup_planes};
STEREOMAP_REGISTER_COMMAND(kPlanes);

}  // namespace
}  // namespace stereomap::cli
