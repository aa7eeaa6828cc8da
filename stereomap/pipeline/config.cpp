#include "stereomap/pipeline/config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/core/number_text.h"

namespace stereomap::pipeline {

namespace {

PipelineConfig thesis_base(const std::string& name, const std::string& vision_preset_name) {
  PipelineConfig c;
  c.preset = name;
  c.matcher = *stereo::apply_matcher_preset("thesis");
  c.vision = *vision::vision_preset(vision_preset_name);
  c.distance = DistanceSource::kThesisTable;
  c.projection.scaling = mapping::LateralScaling::kThesis;
  // The thesis drew every detection and carved no free space.
  c.projection.free_range_mm = 0.0;
  c.overlay = false;
  return c;
}

// --- YAML reading: every key is checked against the ones this field knows. ---

class Reader {
 public:
  Reader(const std::string& file) : file_(file) {}

  Status fail(const std::string& field, const std::string& what) const {
    return Status::error(file_ + ": " + field + ": " + what);
  }

  /// Fails on keys of `node` that are not in `known`.
  Status only(const YAML::Node& node, const std::string& path,
              std::initializer_list<const char*> known) const {
    if (!node.IsMap()) return fail(path.empty() ? "(top level)" : path, "must be a mapping");
    std::set<std::string> k(known.begin(), known.end());
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (!k.count(key)) {
        std::string list;
        for (const char* s : known) list += (list.empty() ? "" : ", ") + std::string(s);
        return fail(path.empty() ? field_text(key) : path + "." + field_text(key),
                    "unknown key (known: " + list + ")");
      }
    }
    return Status::ok();
  }

  template <typename T>
  Status get(const YAML::Node& node, const char* key, const std::string& path, T& dst) const {
    const YAML::Node v = node[key];
    if (!v) return Status::ok();
    const std::string field = path.empty() ? key : path + "." + key;
    try {
      dst = v.as<T>();
    } catch (const YAML::Exception&) {
      return fail(field, "has the wrong type (" + describe<T>() + " expected)");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(dst)) return fail(field, "must be a finite number");
    }
    return Status::ok();
  }

  Status get_opt(const YAML::Node& node, const char* key, const std::string& path,
                 std::optional<double>& dst) const {
    if (!node[key]) return Status::ok();
    double v = 0;
    STEREOMAP_RETURN_IF_ERROR(get(node, key, path, v));
    dst = v;
    return Status::ok();
  }

 private:
  template <typename T>
  static std::string describe() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else return "text";
  }
  std::string file_;
};

// A key whose text names one of `choices`; the message lists them.
template <typename E>
Status get_choice(const Reader& r, const YAML::Node& node, const char* key,
                  const std::string& path, const std::vector<std::pair<const char*, E>>& choices,
                  E& dst) {
  std::string text;
  STEREOMAP_RETURN_IF_ERROR(r.get(node, key, path, text));
  if (text.empty()) return Status::ok();
  std::string list;
  for (const auto& [name, value] : choices) {
    if (text == name) {
      dst = value;
      return Status::ok();
    }
    list += (list.empty() ? "" : ", ") + std::string(name);
  }
  return r.fail(path + "." + key, "'" + field_text(text) + "': must be one of " + list);
}

template <typename E>
const char* name_of(const std::vector<std::pair<const char*, E>>& choices, E value) {
  for (const auto& [name, v] : choices) {
    if (v == value) return name;
  }
  return "?";
}

const std::vector<std::pair<const char*, stereo::CensusWindow>> kCensusNames = {
    {"5x5", stereo::CensusWindow::k5x5},
    {"7x7", stereo::CensusWindow::k7x7},
    {"9x7", stereo::CensusWindow::k9x7}};
const std::vector<std::pair<const char*, stereo::P2Adaptation>> kP2Names = {
    {"constant", stereo::P2Adaptation::kConstant}, {"intensity", stereo::P2Adaptation::kIntensity}};
const std::vector<std::pair<const char*, stereo::SubpixelMode>> kSubpixelNames = {
    {"none", stereo::SubpixelMode::kNone}, {"parabola", stereo::SubpixelMode::kParabola}};
const std::vector<std::pair<const char*, stereo::MedianMode>> kMedianNames = {
    {"off", stereo::MedianMode::kOff}, {"3x3", stereo::MedianMode::k3x3}};
const std::vector<std::pair<const char*, vision::BinMode>> kBinModeNames = {
    {"levels", vision::BinMode::kLevels},
    {"fixed", vision::BinMode::kFixed},
    {"depth", vision::BinMode::kDepth}};
const std::vector<std::pair<const char*, stereo::FillMode>> kFillNames = {
    {"none", stereo::FillMode::kNone}, {"background", stereo::FillMode::kBackground}};

Status apply_sgm_yaml(const YAML::Node& g, const Reader& r, stereo::SemiGlobalOptions& o) {
  const std::string path = "matcher.sgm";
  STEREOMAP_RETURN_IF_ERROR(r.only(g, path, {"census", "prefilter_sigma_px", "intensity_weight", "intensity_cap", "paths", "p1", "p2", "p2_adaptation",
                                             "uniqueness_ratio", "subpixel", "lr_max_diff",
                                             "median", "speckle_window_size", "speckle_range_px",
                                             "fill", "fill_max_width_px", "threads", "memory_mib",
                                             "band_overlap_rows"}));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "census", path, kCensusNames, o.census));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "prefilter_sigma_px", path, o.prefilter_sigma_px));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "intensity_weight", path, o.intensity_weight));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "intensity_cap", path, o.intensity_cap));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "paths", path, o.paths));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "p1", path, o.p1));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "p2", path, o.p2));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "p2_adaptation", path, kP2Names, o.p2_adaptation));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "uniqueness_ratio", path, o.uniqueness_ratio));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "subpixel", path, kSubpixelNames, o.subpixel));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "lr_max_diff", path, o.lr_max_diff));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "median", path, kMedianNames, o.median));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "speckle_window_size", path, o.speckle_window_size));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "speckle_range_px", path, o.speckle_range_px));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "fill", path, kFillNames, o.fill));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "fill_max_width_px", path, o.fill_max_width_px));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "threads", path, o.threads));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "memory_mib", path, o.memory_mib));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "band_overlap_rows", path, o.band_overlap_rows));
  return Status::ok();
}

const std::vector<std::pair<const char*, stereo::SgbmMode>> kSgbmModeNames = {
    {"sgbm", stereo::SgbmMode::kFivePaths},
    {"hh", stereo::SgbmMode::kEightPaths},
    {"3way", stereo::SgbmMode::kThreeWay}};

// OpenCV SGBM's settings, for measuring it as a peer with its best settings.
Status apply_sgbm_yaml(const YAML::Node& g, const Reader& r, stereo::OpenCvSGBMOptions& o) {
  const std::string path = "matcher.sgbm";
  STEREOMAP_RETURN_IF_ERROR(r.only(g, path, {"block_size", "p1", "p2", "pre_filter_cap",
                                             "uniqueness_ratio", "speckle_window_size",
                                             "speckle_range", "disp12_max_diff", "mode"}));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "block_size", path, o.block_size));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "p1", path, o.p1));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "p2", path, o.p2));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "pre_filter_cap", path, o.pre_filter_cap));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "uniqueness_ratio", path, o.uniqueness_ratio));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "speckle_window_size", path, o.speckle_window_size));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "speckle_range", path, o.speckle_range));
  STEREOMAP_RETURN_IF_ERROR(r.get(g, "disp12_max_diff", path, o.disp12_max_diff));
  STEREOMAP_RETURN_IF_ERROR(get_choice(r, g, "mode", path, kSgbmModeNames, o.mode));
  return Status::ok();
}

Status apply_yaml(const YAML::Node& root, const Reader& r, PipelineConfig& c) {
  STEREOMAP_RETURN_IF_ERROR(r.only(root, "", {"preset", "matcher", "bins", "floor", "hss", "meld",
                                              "planes", "distance", "projection", "window", "grid",
                                              "overlay", "sonar", "mount", "camera",
                                              "checkpoint_every_frames", "cd_sync_every_frames",
                                              "thumbnails_every_frames"}));
  if (const YAML::Node m = root["matcher"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(m, "matcher", {"kind", "preset", "max_disparity",
                                                    "occlusion_penalty", "match_reward",
                                                    "resist_min_run", "propagate_min_run",
                                                    "overrun_step_min_run", "dissimilarity",
                                                    "sgm", "sgbm"}));
    std::string preset_name;
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "preset", "matcher", preset_name));
    if (!preset_name.empty()) {
      auto p = stereo::apply_matcher_preset(preset_name, c.matcher);
      if (!p) return r.fail("matcher.preset", p.status().message());
      c.matcher = *p;
    }
    std::string kind;
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "kind", "matcher", kind));
    if (!kind.empty()) {
      auto k = stereo::parse_matcher_kind(kind);
      if (!k) return r.fail("matcher.kind", k.status().message());
      c.matcher.kind = *k;
    }
    if (m["max_disparity"]) c.window.derive_max_disparity = false;
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "max_disparity", "matcher", c.matcher.max_disparity));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "occlusion_penalty", "matcher", c.matcher.bt.occlusion_penalty));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "match_reward", "matcher", c.matcher.bt.match_reward));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "resist_min_run", "matcher", c.matcher.bt.resist_min_run));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "propagate_min_run", "matcher", c.matcher.bt.propagate_min_run));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "overrun_step_min_run", "matcher", c.matcher.bt.overrun_step_min_run));
    std::string dis;
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "dissimilarity", "matcher", dis));
    if (dis == "one-sided") c.matcher.bt.dissimilarity = stereo::DissimilarityMode::kOneSided;
    else if (dis == "symmetric") c.matcher.bt.dissimilarity = stereo::DissimilarityMode::kSymmetric;
    else if (!dis.empty()) return r.fail("matcher.dissimilarity", "'" + field_text(dis) + "': must be one-sided or symmetric");
    if (const YAML::Node g = m["sgm"]) STEREOMAP_RETURN_IF_ERROR(apply_sgm_yaml(g, r, c.matcher.sgm));
    if (const YAML::Node g = m["sgbm"]) STEREOMAP_RETURN_IF_ERROR(apply_sgbm_yaml(g, r, c.matcher.sgbm));
  }
  if (const YAML::Node b = root["bins"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(b, "bins", {"mode", "step_px", "depth_step_mm"}));
    STEREOMAP_RETURN_IF_ERROR(get_choice(r, b, "mode", "bins", kBinModeNames, c.vision.bins.mode));
    STEREOMAP_RETURN_IF_ERROR(r.get(b, "step_px", "bins", c.vision.bins.step_px));
    STEREOMAP_RETURN_IF_ERROR(r.get(b, "depth_step_mm", "bins", c.vision.bins.depth_step_mm));
  }
  if (const YAML::Node f = root["floor"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(f, "floor", {"mode", "tolerance_levels",
                                                  "min_obstacle_height_mm", "ceiling_height_mm"}));
    std::string mode;
    STEREOMAP_RETURN_IF_ERROR(r.get(f, "mode", "floor", mode));
    if (mode == "off") c.vision.floor.mode = vision::FloorMode::kOff;
    else if (mode == "floor") c.vision.floor.mode = vision::FloorMode::kFloor;
    else if (mode == "floor-and-ceiling") c.vision.floor.mode = vision::FloorMode::kFloorAndCeiling;
    else if (!mode.empty()) return r.fail("floor.mode", "'" + field_text(mode) + "': must be off, floor or floor-and-ceiling");
    STEREOMAP_RETURN_IF_ERROR(r.get(f, "tolerance_levels", "floor", c.vision.floor.tolerance_levels));
    STEREOMAP_RETURN_IF_ERROR(r.get(f, "min_obstacle_height_mm", "floor", c.vision.floor.min_obstacle_height_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(f, "ceiling_height_mm", "floor", c.vision.floor.ceiling_height_mm));
  }
  STEREOMAP_RETURN_IF_ERROR(r.get(root, "hss", "", c.vision.spikes.max_run));
  if (const YAML::Node m = root["meld"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(m, "meld", {"mask", "proximity", "variance",
                                                 "min_range_mm", "max_range_mm"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "mask", "meld", c.vision.meld.mask_level));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "min_range_mm", "meld", c.vision.range.min_range_mm));
    if (m["max_range_mm"]) c.window.derive_mask_range = false;
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "max_range_mm", "meld", c.vision.range.max_range_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "proximity", "meld", c.vision.meld.proximity_px));
    STEREOMAP_RETURN_IF_ERROR(r.get(m, "variance", "meld", c.vision.meld.variance_levels));
    // Labelling starts where masking stops: levels below the mask are gone anyway.
    c.vision.labels.min_level = c.vision.meld.mask_level;
  }
  if (const YAML::Node p = root["planes"]) {
    // The hull never reached the map (a plane is drawn over its columns at one range, which the
    // hull does not change: identical maps measured, docs/configuration.md), so `run` no longer
    // takes it; `stereomap planes --hull` still computes it.
    if (p["hull"]) {
      return r.fail("planes.hull", "removed: the hull never changed the map (`stereomap planes "
                                   "--hull` still computes it)");
    }
    STEREOMAP_RETURN_IF_ERROR(r.only(p, "planes", {"min_pixels", "max_spread_px"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "min_pixels", "planes", c.vision.planes.min_pixels));
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "max_spread_px", "planes", c.vision.planes.max_spread_px));
  }
  if (const YAML::Node d = root["distance"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(d, "distance", {"model", "offset_px", "table_mm"}));
    std::string model;
    STEREOMAP_RETURN_IF_ERROR(r.get(d, "model", "distance", model));
    if (model == "pinhole") c.distance = DistanceSource::kPinhole;
    else if (model == "thesis") c.distance = DistanceSource::kThesisTable;
    else if (model == "table") c.distance = DistanceSource::kUserTable;
    else if (!model.empty()) return r.fail("distance.model", "'" + field_text(model) + "': must be pinhole, thesis or table");
    STEREOMAP_RETURN_IF_ERROR(r.get(d, "offset_px", "distance", c.disparity_offset_px));
    if (d["table_mm"]) {
      STEREOMAP_RETURN_IF_ERROR(r.get(d, "table_mm", "distance", c.distance_table_mm));
    }
  }
  if (const YAML::Node p = root["projection"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(p, "projection", {"scaling", "min_range_mm", "max_range_mm",
                                                       "free_range_mm", "free_ray_spacing_mm",
                                                       "min_plane_height_mm"}));
    std::string scaling;
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "scaling", "projection", scaling));
    if (scaling == "pinhole") c.projection.scaling = mapping::LateralScaling::kPinhole;
    else if (scaling == "thesis") c.projection.scaling = mapping::LateralScaling::kThesis;
    else if (!scaling.empty()) return r.fail("projection.scaling", "'" + field_text(scaling) + "': must be pinhole or thesis");
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "min_range_mm", "projection", c.projection.min_range_mm));
    if (p["max_range_mm"]) c.window.derive_projection_range = false;
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "max_range_mm", "projection", c.projection.max_range_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "free_range_mm", "projection", c.projection.free_range_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "free_ray_spacing_mm", "projection", c.projection.free_ray_spacing_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(p, "min_plane_height_mm", "projection", c.projection.min_plane_height_mm));
  }
  if (const YAML::Node w = root["window"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(w, "window", {"enabled", "near_mm", "max_disparity_cap",
                                                   "disparity_error_px", "depth_error_mm",
                                                   "far_cap_mm"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "enabled", "window", c.window.enabled));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "near_mm", "window", c.window.near_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "max_disparity_cap", "window", c.window.max_disparity_cap));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "disparity_error_px", "window", c.window.disparity_error_px));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "depth_error_mm", "window", c.window.depth_error_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(w, "far_cap_mm", "window", c.window.far_cap_mm));
  }
  if (const YAML::Node g = root["grid"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(g, "grid", {"resolution_mm"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(g, "resolution_mm", "grid", c.grid.resolution_mm));
  }
  if (const YAML::Node o = root["overlay"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(o, "overlay", {"enabled", "hit_probability",
                                                    "miss_probability", "min_probability",
                                                    "max_probability"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(o, "enabled", "overlay", c.overlay));
    STEREOMAP_RETURN_IF_ERROR(r.get(o, "hit_probability", "overlay", c.occupancy.hit_probability));
    STEREOMAP_RETURN_IF_ERROR(r.get(o, "miss_probability", "overlay", c.occupancy.miss_probability));
    STEREOMAP_RETURN_IF_ERROR(r.get(o, "min_probability", "overlay", c.occupancy.min_probability));
    STEREOMAP_RETURN_IF_ERROR(r.get(o, "max_probability", "overlay", c.occupancy.max_probability));
  }
  if (const YAML::Node s = root["sonar"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(s, "sonar", {"cone_deg", "min_range_mm", "max_range_mm",
                                                  "range_tolerance_mm"}));
    STEREOMAP_RETURN_IF_ERROR(r.get(s, "cone_deg", "sonar", c.sonar.cone_deg));
    STEREOMAP_RETURN_IF_ERROR(r.get(s, "min_range_mm", "sonar", c.sonar.min_range_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(s, "max_range_mm", "sonar", c.sonar.max_range_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get(s, "range_tolerance_mm", "sonar", c.sonar.range_tolerance_mm));
  }
  if (const YAML::Node m = root["mount"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(m, "mount", {"yaw_deg", "offset_x_mm", "offset_y_mm",
                                                  "height_mm", "tilt_deg"}));
    STEREOMAP_RETURN_IF_ERROR(r.get_opt(m, "yaw_deg", "mount", c.mount_yaw_deg));
    STEREOMAP_RETURN_IF_ERROR(r.get_opt(m, "offset_x_mm", "mount", c.mount_offset_x_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get_opt(m, "offset_y_mm", "mount", c.mount_offset_y_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get_opt(m, "height_mm", "mount", c.mount_height_mm));
    STEREOMAP_RETURN_IF_ERROR(r.get_opt(m, "tilt_deg", "mount", c.mount_tilt_deg));
  }
  if (const YAML::Node cam = root["camera"]) {
    STEREOMAP_RETURN_IF_ERROR(r.only(cam, "camera", {"fx", "fy", "cx", "cy", "baseline_mm"}));
    for (const char* key : {"fx", "cx", "cy", "baseline_mm"}) {
      if (!cam[key]) return r.fail(std::string("camera.") + key, "missing (camera needs fx, cx, cy, baseline_mm)");
    }
    c.camera.use = true;
    STEREOMAP_RETURN_IF_ERROR(r.get(cam, "fx", "camera", c.camera.fx));
    c.camera.fy = c.camera.fx;
    STEREOMAP_RETURN_IF_ERROR(r.get(cam, "fy", "camera", c.camera.fy));
    STEREOMAP_RETURN_IF_ERROR(r.get(cam, "cx", "camera", c.camera.cx));
    STEREOMAP_RETURN_IF_ERROR(r.get(cam, "cy", "camera", c.camera.cy));
    STEREOMAP_RETURN_IF_ERROR(r.get(cam, "baseline_mm", "camera", c.camera.baseline_mm));
  }
  STEREOMAP_RETURN_IF_ERROR(r.get(root, "checkpoint_every_frames", "", c.checkpoint_every_frames));
  STEREOMAP_RETURN_IF_ERROR(r.get(root, "cd_sync_every_frames", "", c.cd_sync_every_frames));
  STEREOMAP_RETURN_IF_ERROR(r.get(root, "thumbnails_every_frames", "", c.thumbnails_every_frames));
  return Status::ok();
}

}  // namespace

std::vector<std::string> preset_names() {
  return {"default", "thesis-corridor", "thesis-lowlight", "thesis-open-area"};
}

Expected<PipelineConfig> preset(const std::string& name) {
  if (name == "default") {
    PipelineConfig c;
    c.preset = name;
    // Our semi-global matcher (docs/accuracy.md has the comparison with bt and OpenCV SGBM),
    // with enough disparity range to see 0.5 m with the default rig (fx·B = 22 500 px·mm):
    // d = 22 500 / Z. The bt settings stay the thesis's, for --matcher bt.
    c.matcher = *stereo::apply_matcher_preset("thesis");
    c.matcher.kind = stereo::MatcherKind::kSemiGlobal;
    c.matcher.max_disparity = 48;
    // Maps prefer the measured pixels only: with sgm's fill the forward corridor maps at F1
    // 0.72 instead of 0.89 (docs/accuracy.md, "Matchers in the maps"); `disparity` keeps it.
    c.matcher.sgm.fill = stereo::FillMode::kNone;
    c.vision = *vision::vision_preset("default");
    // The stages run on the matcher's sub-pixel output in bins of 100 mm of range (one cell of
    // the default grid), keep what lies within 5 m, and planes of at least 120 pixels: measured
    // on the corridor both ways against whole levels, quarter-pixel bins and other depth steps
    // (docs/accuracy.md, "Sub-pixel bins").
    c.vision.bins = {.mode = vision::BinMode::kDepth, .step_px = 0.25, .depth_step_mm = 100.0};
    c.vision.range = {.min_range_mm = 0.0, .max_range_mm = 5000.0};
    c.vision.meld.mask_level = 1;
    c.vision.labels.min_level = 1;
    c.vision.planes.min_pixels = 120;
    // A height band: only what lies between 50 mm and 2 m above the floor is in a ground
    // robot's way. Above 2 m sit ceilings, lamps and door lintels; the lintels closed the
    // forward corridor's doorways (docs/accuracy.md, "Sub-pixel bins").
    c.vision.floor.mode = vision::FloorMode::kFloorAndCeiling;
    c.vision.floor.ceiling_height_mm = 2000.0;
    // D and the far ranges above are the simulated rig's (fx·B = 22 500 px·mm); on any other
    // rig they are derived from the window (derive_for_rig).
    c.window.enabled = true;
    c.distance = DistanceSource::kPinhole;
    c.projection.max_range_mm = 5000.0;
    // Columns where nothing was matched carve free space only this far: less than a corridor's
    // half-width, so an undetected low-texture wall is left unknown rather than wiped out.
    c.projection.free_range_mm = 600.0;
    c.overlay = true;
    return c;
  }
  if (name == "thesis-corridor") return thesis_base(name, "corridor");
  if (name == "thesis-lowlight") return thesis_base(name, "lowlight");
  if (name == "thesis-open-area") return thesis_base(name, "open-area");
  std::string list;
  for (const auto& n : preset_names()) list += (list.empty() ? "" : ", ") + n;
  return Status::error("preset '" + field_text(name) + "': unknown; known presets are " + list);
}

Expected<PipelineConfig> parse_config(const std::string& yaml_text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Status::error(name + ": not valid YAML (line " + std::to_string(e.mark.line + 1) + ")");
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  Reader r(name);
  std::string preset_name = "default";
  if (root.IsMap() && root["preset"]) {
    STEREOMAP_RETURN_IF_ERROR(r.get(root, "preset", "", preset_name));
  }
  auto c = preset(preset_name);
  if (!c) return r.fail("preset", c.status().message());
  try {
    STEREOMAP_RETURN_IF_ERROR(apply_yaml(root, r, *c));
  } catch (const YAML::Exception& e) {
    // A section given as a scalar (`planes: x`) throws from yaml-cpp's subscript (found by
    // fuzz/config_fuzzer); every other shape error is named by the Reader.
    return Status::error(name + ": not a configuration: a section is not a mapping (line " +
                         std::to_string(e.mark.line + 1) + ")");
  }
  Status st = validate(*c);
  if (!st) return Status::error(name + ": " + st.message());
  return c;
}

Expected<PipelineConfig> load_config(const std::filesystem::path& path) {
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  auto text = read_file(path, kMaxSettingsFileBytes, "a configuration");
  if (!text) return text.status();
  return parse_config(*text, path.string());
}

Status validate(const PipelineConfig& c) {
  STEREOMAP_RETURN_IF_ERROR(stereo::validate(c.matcher));
  STEREOMAP_RETURN_IF_ERROR(vision::validate(c.vision));
  STEREOMAP_RETURN_IF_ERROR(mapping::validate(c.projection));
  STEREOMAP_RETURN_IF_ERROR(mapping::validate(c.grid));
  STEREOMAP_RETURN_IF_ERROR(mapping::validate(c.occupancy));
  STEREOMAP_RETURN_IF_ERROR(mapping::validate(c.sonar));
  if (!(std::abs(c.disparity_offset_px) <= 50)) {
    return Status::error("distance.offset_px = " + std::to_string(c.disparity_offset_px) +
                         ": must be in [-50, 50]");
  }
  if (c.distance == DistanceSource::kUserTable) {
    if (c.distance_table_mm.empty()) {
      return Status::error("distance.table_mm: needed when distance.model is table");
    }
    mapping::DistanceModelOptions d;
    d.kind = mapping::DistanceModelKind::kTable;
    d.table_mm = c.distance_table_mm;
    STEREOMAP_RETURN_IF_ERROR(mapping::validate(d));
  }
  const RangeWindow& w = c.window;
  if (!(w.near_mm > 0 && w.near_mm <= 1e6)) {
    return Status::error("window.near_mm = " + number_text(w.near_mm) + ": must be in (0, 1e6]");
  }
  if (w.max_disparity_cap < 16 || w.max_disparity_cap > 255) {
    return Status::error("window.max_disparity_cap = " + std::to_string(w.max_disparity_cap) +
                         ": must be in [16, 255]");
  }
  if (!(w.disparity_error_px > 0 && w.disparity_error_px <= 4)) {
    return Status::error("window.disparity_error_px = " + number_text(w.disparity_error_px) +
                         ": must be in (0, 4]");
  }
  if (!(w.depth_error_mm > 0 && w.depth_error_mm <= 10000)) {
    return Status::error("window.depth_error_mm = " + number_text(w.depth_error_mm) +
                         ": must be in (0, 10000]");
  }
  if (!(w.far_cap_mm > 0 && w.far_cap_mm <= 1e6)) {
    return Status::error("window.far_cap_mm = " + number_text(w.far_cap_mm) + ": must be in (0, 1e6]");
  }
  if (c.checkpoint_every_frames < 1 || c.checkpoint_every_frames > 100000) {
    return Status::error("checkpoint_every_frames = " + std::to_string(c.checkpoint_every_frames) +
                         ": must be in [1, 100000]");
  }
  if (c.cd_sync_every_frames < -1 || c.cd_sync_every_frames > 100000) {
    return Status::error("cd_sync_every_frames = " + std::to_string(c.cd_sync_every_frames) +
                         ": must be in [-1, 100000] (0: at checkpoints, -1: never)");
  }
  if (c.thumbnails_every_frames < 0 || c.thumbnails_every_frames > 100000) {
    return Status::error("thumbnails_every_frames = " + std::to_string(c.thumbnails_every_frames) +
                         ": must be in [0, 100000] (0: none)");
  }
  if (c.camera.use && (!(c.camera.fx > 0) || !(c.camera.fy > 0) || !(c.camera.baseline_mm > 0))) {
    return Status::error("camera: fx, fy and baseline_mm must be > 0");
  }
  if (c.mount_height_mm && !(*c.mount_height_mm >= 0)) {
    return Status::error("mount.height_mm: must be >= 0");
  }
  return Status::ok();
}

Status derive_for_rig(PipelineConfig& c, const StereoRig& rig) {
  RangeWindow& w = c.window;
  w.derived.clear();
  if (!w.enabled) return Status::ok();
  const double fb = rig.intrinsics.fx * rig.baseline_mm;
  if (!(fb > 0)) return Status::error("camera: fx·B must be > 0 to derive the range window");
  const double d0 = c.disparity_offset_px;
  const std::string rig_text = "fx·B = " + number_text(fb) + " px·mm";
  if (w.derive_max_disparity) {
    // Clamped as a double: fx·B is only checked to be finite and > 0, so the D it wants can be
    // past any int (a cast would be undefined behaviour).
    const double wanted = std::ceil(fb / w.near_mm - d0);
    const int width_limit = std::max(1, rig.intrinsics.width - 1);
    const int d = static_cast<int>(
        std::clamp(wanted, 1.0, static_cast<double>(std::min(w.max_disparity_cap, width_limit))));
    c.matcher.max_disparity = d;
    w.derived.push_back("matcher.max_disparity = " + std::to_string(d) + ": sees from " +
                        number_text(std::round(fb / (d + d0))) + " mm (window.near_mm " +
                        number_text(w.near_mm) + " wants D = " + number_text(wanted) +
                        ", at most window.max_disparity_cap " +
                        std::to_string(w.max_disparity_cap) + "; " + rig_text + ")");
  }
  const double far =
      std::round(std::min(w.far_cap_mm, std::sqrt(w.depth_error_mm * fb / w.disparity_error_px)) /
                 10.0) * 10.0;
  const std::string why = ": a disparity error of " + number_text(w.disparity_error_px) +
                          " px moves a point " + number_text(w.depth_error_mm) +
                          " mm there (window.disparity_error_px, window.depth_error_mm; at most "
                          "window.far_cap_mm " + number_text(w.far_cap_mm) + "; " + rig_text + ")";
  if (w.derive_mask_range) {
    c.vision.range.max_range_mm = far;
    w.derived.push_back("meld.max_range_mm = " + number_text(far) + why);
  }
  if (w.derive_projection_range) {
    c.projection.max_range_mm = far;
    c.projection.free_range_mm = std::min(c.projection.free_range_mm, far);
    w.derived.push_back("projection.max_range_mm = " + number_text(far) + why);
  }
  const double nearest = c.matcher.max_disparity + d0 > 0
                             ? fb / (c.matcher.max_disparity + d0)
                             : std::numeric_limits<double>::infinity();
  const double farthest = std::min(c.projection.max_range_mm,
                                   c.vision.range.max_range_mm > 0 ? c.vision.range.max_range_mm
                                                                   : c.projection.max_range_mm);
  if (!(nearest < farthest)) {
    return Status::error("matcher.max_disparity = " + std::to_string(c.matcher.max_disparity) +
                         " sees nothing nearer than " + number_text(std::round(nearest)) +
                         " mm, beyond meld.max_range_mm/projection.max_range_mm = " +
                         number_text(farthest) + " mm: nothing would be mapped (" + rig_text + ")");
  }
  return Status::ok();
}

Mount effective_mount(const PipelineConfig& c, const Mount& from_input) {
  Mount m = from_input;
  if (c.mount_yaw_deg) m.yaw_rad = deg_to_rad(*c.mount_yaw_deg);
  if (c.mount_offset_x_mm) m.offset_x_mm = *c.mount_offset_x_mm;
  if (c.mount_offset_y_mm) m.offset_y_mm = *c.mount_offset_y_mm;
  if (c.mount_height_mm) m.height_mm = *c.mount_height_mm;
  if (c.mount_tilt_deg) m.tilt_rad = deg_to_rad(*c.mount_tilt_deg);
  return m;
}

nlohmann::json to_json(const PipelineConfig& c, const StereoRig& rig, const Mount& mount) {
  using nlohmann::json;
  const auto& bt = c.matcher.bt;
  json j;
  j["preset"] = c.preset;
  j["checkpoint_every_frames"] = c.checkpoint_every_frames;
  j["cd_sync_every_frames"] = c.cd_sync_every_frames;
  j["thumbnails_every_frames"] = c.thumbnails_every_frames;
  j["matcher"] = {{"kind", std::string(stereo::to_string(c.matcher.kind))},
                  {"max_disparity", c.matcher.max_disparity},
                  {"occlusion_penalty", bt.occlusion_penalty},
                  {"match_reward", bt.match_reward},
                  {"resist_min_run", bt.resist_min_run},
                  {"propagate_min_run", bt.propagate_min_run},
                  {"overrun_step_min_run", bt.overrun_step_min_run}};
  const auto& sg = c.matcher.sgm;
  j["matcher"]["sgm"] = {{"census", name_of(kCensusNames, sg.census)},
                         {"prefilter_sigma_px", sg.prefilter_sigma_px},
                         {"intensity_weight", sg.intensity_weight},
                         {"intensity_cap", sg.intensity_cap},
                         {"paths", sg.paths},
                         {"p1", sg.p1},
                         {"p2", sg.p2},
                         {"p2_adaptation", name_of(kP2Names, sg.p2_adaptation)},
                         {"uniqueness_ratio", sg.uniqueness_ratio},
                         {"subpixel", name_of(kSubpixelNames, sg.subpixel)},
                         {"lr_max_diff", sg.lr_max_diff},
                         {"median", name_of(kMedianNames, sg.median)},
                         {"speckle_window_size", sg.speckle_window_size},
                         {"speckle_range_px", sg.speckle_range_px},
                         {"fill", name_of(kFillNames, sg.fill)},
                         {"fill_max_width_px", sg.fill_max_width_px},
                         {"threads", sg.threads},
                         {"memory_mib", sg.memory_mib},
                         {"band_overlap_rows", sg.band_overlap_rows}};
  const char* floor_mode = c.vision.floor.mode == vision::FloorMode::kOff     ? "off"
                           : c.vision.floor.mode == vision::FloorMode::kFloor ? "floor"
                                                                              : "floor-and-ceiling";
  j["floor"] = {{"mode", floor_mode},
                {"tolerance_levels", c.vision.floor.tolerance_levels},
                {"min_obstacle_height_mm", c.vision.floor.min_obstacle_height_mm},
                {"ceiling_height_mm", c.vision.floor.ceiling_height_mm}};
  j["bins"] = {{"mode", name_of(kBinModeNames, c.vision.bins.mode)},
               {"step_px", c.vision.bins.step_px},
               {"depth_step_mm", c.vision.bins.depth_step_mm}};
  j["hss"] = c.vision.spikes.max_run;
  j["meld"] = {{"mask", c.vision.meld.mask_level},
               {"proximity", c.vision.meld.proximity_px},
               {"variance", c.vision.meld.variance_levels},
               {"min_range_mm", c.vision.range.min_range_mm},
               {"max_range_mm", c.vision.range.max_range_mm}};
  j["planes"] = {{"min_pixels", c.vision.planes.min_pixels},
                 {"max_spread_px", c.vision.planes.max_spread_px}};
  j["distance"] = {{"model", c.distance == DistanceSource::kPinhole       ? "pinhole"
                             : c.distance == DistanceSource::kThesisTable ? "thesis"
                                                                          : "table"},
                   {"offset_px", c.disparity_offset_px},
                   {"max_range_mm", c.projection.max_range_mm}};
  j["projection"] = {{"scaling", c.projection.scaling == mapping::LateralScaling::kPinhole
                                     ? "pinhole"
                                     : "thesis"},
                     {"min_range_mm", c.projection.min_range_mm},
                     {"max_range_mm", c.projection.max_range_mm},
                     {"free_range_mm", c.projection.free_range_mm},
                     {"min_plane_height_mm", c.projection.min_plane_height_mm}};
  j["window"] = {{"enabled", c.window.enabled},
                 {"near_mm", c.window.near_mm},
                 {"max_disparity_cap", c.window.max_disparity_cap},
                 {"disparity_error_px", c.window.disparity_error_px},
                 {"depth_error_mm", c.window.depth_error_mm},
                 {"far_cap_mm", c.window.far_cap_mm},
                 {"derived", c.window.derived}};
  j["grid"] = {{"resolution_mm", c.grid.resolution_mm}};
  j["overlay"] = {{"enabled", c.overlay},
                  {"hit_probability", c.occupancy.hit_probability},
                  {"miss_probability", c.occupancy.miss_probability},
                  {"min_probability", c.occupancy.min_probability},
                  {"max_probability", c.occupancy.max_probability}};
  const Intrinsics& in = rig.intrinsics;
  j["camera"] = {{"fx", in.fx}, {"fy", in.fy}, {"cx", in.cx}, {"cy", in.cy},
                 {"width", in.width}, {"height", in.height}, {"baseline_mm", rig.baseline_mm},
                 {"hfov_deg", in.fx > 0 ? rad_to_deg(2 * std::atan(in.width / (2 * in.fx))) : 0.0}};
  j["mount"] = {{"yaw_deg", rad_to_deg(mount.yaw_rad)}, {"offset_x_mm", mount.offset_x_mm},
                {"offset_y_mm", mount.offset_y_mm}, {"height_mm", mount.height_mm},
                {"tilt_deg", rad_to_deg(mount.tilt_rad)}};
  return j;
}

}  // namespace stereomap::pipeline
