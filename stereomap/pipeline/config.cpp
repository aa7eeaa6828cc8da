#include "stereomap/pipeline/config.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <sstream>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/core/number_text.h"
#include "stereomap/core/range.h"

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

template <typename E>
using Names = std::vector<std::pair<const char*, E>>;

const Names<stereo::CensusWindow> kCensusNames = {{"5x5", stereo::CensusWindow::k5x5},
                                                  {"7x7", stereo::CensusWindow::k7x7},
                                                  {"9x7", stereo::CensusWindow::k9x7}};
const Names<stereo::P2Adaptation> kP2Names = {{"constant", stereo::P2Adaptation::kConstant},
                                              {"intensity", stereo::P2Adaptation::kIntensity}};
const Names<stereo::SubpixelMode> kSubpixelNames = {{"none", stereo::SubpixelMode::kNone},
                                                    {"parabola", stereo::SubpixelMode::kParabola}};
const Names<stereo::MedianMode> kMedianNames = {{"off", stereo::MedianMode::kOff},
                                                {"3x3", stereo::MedianMode::k3x3}};
const Names<vision::BinMode> kBinModeNames = {{"levels", vision::BinMode::kLevels},
                                              {"fixed", vision::BinMode::kFixed},
                                              {"depth", vision::BinMode::kDepth}};
const Names<stereo::FillMode> kFillNames = {{"none", stereo::FillMode::kNone},
                                            {"background", stereo::FillMode::kBackground}};
const Names<stereo::SgbmMode> kSgbmModeNames = {{"sgbm", stereo::SgbmMode::kFivePaths},
                                                {"hh", stereo::SgbmMode::kEightPaths},
                                                {"3way", stereo::SgbmMode::kThreeWay}};
const Names<stereo::DissimilarityMode> kDissimilarityNames = {
    {"one-sided", stereo::DissimilarityMode::kOneSided},
    {"symmetric", stereo::DissimilarityMode::kSymmetric}};
const Names<vision::FloorMode> kFloorModeNames = {
    {"off", vision::FloorMode::kOff},
    {"floor", vision::FloorMode::kFloor},
    {"floor-and-ceiling", vision::FloorMode::kFloorAndCeiling}};
const Names<DistanceSource> kDistanceNames = {{"pinhole", DistanceSource::kPinhole},
                                              {"thesis", DistanceSource::kThesisTable},
                                              {"table", DistanceSource::kUserTable}};
const Names<mapping::LateralScaling> kScalingNames = {
    {"pinhole", mapping::LateralScaling::kPinhole}, {"thesis", mapping::LateralScaling::kThesis}};

// --- The configuration's keys, each declared once. ---
// declare_keys(v, c) names every key of the file format with the field it sets and its Doc (unit,
// range, meaning), in the order the reader applies them. The reader (Reader below: it also
// checks each given value against its range), the writer of summary.json's settings (Writer), the
// lists of known keys (Keys) and docs/configuration.md's table (Documenter, `stereomap config
// --keys`) are all made from it, so a key is spelled in one place and what is written reads back.
// V has value(path, field, doc), choice(path, names, field, doc) and matcher_kind(path, field,
// doc), each returning a Status.
struct Doc {
  const char* unit = "";
  /// The values the reader takes for a number; unbounded = any finite number.
  Range range{};
  /// The rule in words where the range alone does not say it all ("(p1, 2000]", "4 or 8").
  const char* rule = "";
  const char* meaning = "";
  /// Said after the default value: where it comes from, how other presets differ.
  const char* about_default = "";
};

template <typename V>
Status declare_keys(V& v, PipelineConfig& c) {
  auto& m = c.matcher;
  auto& bt = m.bt;
  auto& sg = m.sgm;
  auto& cv = m.sgbm;
  auto& vis = c.vision;
  auto& pr = c.projection;
  auto& w = c.window;
  auto& oc = c.occupancy;
  auto& so = c.sonar;
  auto& cam = c.camera;
#define SM_KEY(path, field, ...) STEREOMAP_RETURN_IF_ERROR(v.value(path, field, Doc{__VA_ARGS__}))
#define SM_CHOICE(path, names, field, ...) \
  STEREOMAP_RETURN_IF_ERROR(v.choice(path, names, field, Doc{__VA_ARGS__}))
  SM_KEY("preset", c.preset, .rule = "a preset name (above)", .meaning = "starting values");
  STEREOMAP_RETURN_IF_ERROR(v.matcher_kind("matcher.kind", m.kind, Doc{
      .meaning = "the stereo matcher; `ground-truth` reads a simulated data set's `gt/disparity` "
                 "instead (the ceiling matchers are measured against; any other input is an error "
                 "naming the missing folder)",
      .about_default = "(`bt` in the thesis presets)"}));
  // Applied by apply_yaml before every other matcher key, so only declared here.
  STEREOMAP_RETURN_IF_ERROR(v.matcher_preset("matcher.preset", Doc{
      .rule = "`birchfield`, `thesis`",
      .meaning = "applied before the other matcher keys: `bt` with OpenCV 1.x's parameters (25, "
                 "5, 12, 15, 25), or with the thesis's S_CONST (D = 20; 5, 12, 15, 25, 15: "
                 "Table 4.1)"}));
  SM_KEY("matcher.max_disparity", m.max_disparity, .unit = "px", .range = closed(1, 255),
         .rule = "[1, 255], below the image width",
         .meaning = "D, the largest disparity searched; OpenCV rounds it up to a multiple of 16",
         .about_default = "; derived from the rig when a run starts (\"Rig-aware defaults\"), "
                          "48 on the simulated one; 20 in the thesis presets");
  SM_KEY("matcher.occlusion_penalty", bt.occlusion_penalty, .unit = "cost",
         .range = closed(0, 1000), .meaning = "`bt`'s occlusion penalty (OpenCV 1.x's param1)");
  SM_KEY("matcher.match_reward", bt.match_reward, .unit = "cost", .range = closed(0, 255),
         .meaning = "`bt`'s match reward (param2)");
  SM_KEY("matcher.resist_min_run", bt.resist_min_run, .unit = "px", .range = closed(1, 65535),
         .meaning = "`bt`'s \"highly reliable\" run (param3; docs/accuracy.md)");
  SM_KEY("matcher.propagate_min_run", bt.propagate_min_run, .unit = "px",
         .range = closed(1, 65535), .meaning = "`bt`'s \"moderately reliable\" run (param4)");
  SM_KEY("matcher.overrun_step_min_run", bt.overrun_step_min_run, .unit = "px",
         .range = closed(1, 65535), .meaning = "`bt`'s \"slightly reliable\" run (param5)");
  SM_CHOICE("matcher.dissimilarity", kDissimilarityNames, bt.dissimilarity,
            .meaning = "`bt`'s pixel dissimilarity: OpenCV 1.x's form or the paper's");
  SM_CHOICE("matcher.sgm.census", kCensusNames, sg.census, .meaning = "census window of sgm's cost");
  SM_KEY("matcher.sgm.prefilter_sigma_px", sg.prefilter_sigma_px, .unit = "px",
         .range = closed(0, 5),
         .meaning = "Gaussian smoothing before the census (0 off): texture near the Nyquist "
                    "frequency aliases census at whole disparities");
  SM_KEY("matcher.sgm.intensity_weight", sg.intensity_weight, .unit = "bits per level",
         .range = closed(0, 64),
         .meaning = "weight of the Birchfield–Tomasi intensity difference added to census "
                    "(AD-census); 0 = census only");
  SM_KEY("matcher.sgm.intensity_cap", sg.intensity_cap, .unit = "bits", .range = closed(0, 190),
         .meaning = "largest intensity term");
  SM_KEY("matcher.sgm.paths", sg.paths, .range = closed(4, 8), .rule = "4 or 8",
         .meaning = "aggregation directions");
  SM_KEY("matcher.sgm.p1", sg.p1, .unit = "bits", .range = closed(1, 255),
         .meaning = "penalty of a one-level disparity change");
  SM_KEY("matcher.sgm.p2", sg.p2, .unit = "bits", .range = closed(2, 2000), .rule = "(p1, 2000]",
         .meaning = "penalty of larger changes");
  SM_CHOICE("matcher.sgm.p2_adaptation", kP2Names, sg.p2_adaptation,
            .meaning = "P2 / |ΔI| between path neighbours, never below P1");
  SM_KEY("matcher.sgm.uniqueness_ratio", sg.uniqueness_ratio, .unit = "%", .range = closed(0, 99),
         .meaning = "the best cost × 100 / (100 − r) must not exceed the second best (|Δd| > 1)");
  SM_CHOICE("matcher.sgm.subpixel", kSubpixelNames, sg.subpixel, .meaning = "sub-pixel refinement");
  SM_KEY("matcher.sgm.lr_max_diff", sg.lr_max_diff, .unit = "levels", .range = closed(-1, 255),
         .meaning = "left–right check tolerance (the right disparity from the same costs); −1 off");
  SM_CHOICE("matcher.sgm.median", kMedianNames, sg.median, .meaning = "median filter");
  SM_KEY("matcher.sgm.speckle_window_size", sg.speckle_window_size, .unit = "px",
         .range = closed(0, 10000), .meaning = "largest speckle removed; 0 off");
  SM_KEY("matcher.sgm.speckle_range_px", sg.speckle_range_px, .unit = "px",
         .range = closed(0, 255), .meaning = "disparity spread inside one speckle");
  SM_CHOICE("matcher.sgm.fill", kFillNames, sg.fill,
            .meaning = "fill each row's runs of missing pixels with the smaller disparity of their "
                       "ends (the maps take measured pixels only: docs/accuracy.md)",
            .about_default = "(the matcher's own default, and `disparity`'s: `background`)");
  SM_KEY("matcher.sgm.fill_max_width_px", sg.fill_max_width_px, .unit = "px",
         .range = closed(0, 65535), .meaning = "widest run filled; 0 = any");
  SM_KEY("matcher.sgm.threads", sg.threads, .range = closed(0, 256),
         .meaning = "worker threads, 0 = all cores");
  SM_KEY("matcher.sgm.memory_mib", sg.memory_mib, .unit = "MiB", .range = closed(4, 65536),
         .meaning = "working memory; the image is aggregated in row bands that fit it");
  SM_KEY("matcher.sgm.band_overlap_rows", sg.band_overlap_rows, .unit = "rows",
         .range = closed(0, 1024), .meaning = "rows above and below a band where its vertical "
                                              "paths start");
  // OpenCV SGBM's settings, for measuring it as a peer with its best settings.
  SM_KEY("matcher.sgbm.block_size", cv.block_size, .unit = "px", .range = closed(1, 31),
         .rule = "odd, [1, 31]", .meaning = "OpenCV SGBM's block size (the peer, `opencv-sgbm`)");
  SM_KEY("matcher.sgbm.p1", cv.p1, .range = closed(0, 99999), .rule = "[0, p2)",
         .meaning = "OpenCV SGBM's P1");
  SM_KEY("matcher.sgbm.p2", cv.p2, .range = closed(1, 100000), .rule = "(p1, 100000]",
         .meaning = "OpenCV SGBM's P2");
  SM_KEY("matcher.sgbm.pre_filter_cap", cv.pre_filter_cap, .range = closed(1, 63),
         .meaning = "OpenCV SGBM's preFilterCap");
  SM_KEY("matcher.sgbm.uniqueness_ratio", cv.uniqueness_ratio, .unit = "%",
         .range = closed(0, 100), .meaning = "OpenCV SGBM's uniquenessRatio");
  SM_KEY("matcher.sgbm.speckle_window_size", cv.speckle_window_size, .unit = "px",
         .range = closed(0, 10000), .meaning = "OpenCV SGBM's speckleWindowSize");
  SM_KEY("matcher.sgbm.speckle_range", cv.speckle_range, .unit = "px",
         .range = closed(0, 255), .meaning = "OpenCV SGBM's speckleRange");
  SM_KEY("matcher.sgbm.disp12_max_diff", cv.disp12_max_diff, .unit = "px",
         .range = closed(-1, 255), .meaning = "OpenCV SGBM's disp12MaxDiff; −1 off");
  SM_CHOICE("matcher.sgbm.mode", kSgbmModeNames, cv.mode,
            .meaning = "OpenCV SGBM's mode: MODE_SGBM (5 paths), MODE_HH (8), MODE_SGBM_3WAY");
  SM_CHOICE("bins.mode", kBinModeNames, vis.bins.mode,
            .meaning = "what the vision stages label by: whole levels (Matcher::compute, the "
                       "thesis), fixed sub-pixel bins, or bins of constant range step "
                       "(docs/vision.md#disparity-bins)",
            .about_default = "(`levels` in the thesis presets)");
  SM_KEY("bins.step_px", vis.bins.step_px, .unit = "px", .range = closed(0.0625, 4),
         .rule = "a multiple of 1/16 in [1/16, 4]", .meaning = "bin width for `fixed`");
  SM_KEY("bins.depth_step_mm", vis.bins.depth_step_mm, .unit = "mm", .range = closed(1, 10000),
         .meaning = "bin width in range for `depth`");
  SM_CHOICE("floor.mode", kFloorModeNames, vis.floor.mode,
            .meaning = "floor removal, and the ceiling above `ceiling_height_mm` (docs/vision.md)",
            .about_default = "(`off` in the thesis presets)");
  SM_KEY("floor.tolerance_levels", vis.floor.tolerance_levels, .unit = "levels",
         .range = closed(0, 255), .meaning = "matcher error allowed around the floor");
  SM_KEY("floor.min_obstacle_height_mm", vis.floor.min_obstacle_height_mm, .unit = "mm",
         .range = at_least(0), .meaning = "lower points are no obstacle");
  SM_KEY("floor.ceiling_height_mm", vis.floor.ceiling_height_mm, .unit = "mm", .range = above(0),
         .meaning = "higher points are no obstacle either (`floor-and-ceiling`)");
  SM_KEY("hss", vis.spikes.max_run, .unit = "px", .range = closed(0, 254),
         .meaning = "horizontal spike smoothing: vertical runs up to this tall are erased "
                    "(thesis §3.6.1)");
  SM_KEY("meld.mask", vis.meld.mask_level, .unit = "level", .range = closed(1, 255),
         .meaning = "keep levels ≥ this (also the lowest level labelled); unused while "
                    "`meld.max_range_mm` is set",
         .about_default = "(17, 10, 9 in the thesis presets)");
  SM_KEY("meld.min_range_mm", vis.range.min_range_mm, .unit = "mm", .range = closed(0, 1e6),
         .rule = "[0, max_range_mm)", .meaning = "erase what lies nearer than this");
  SM_KEY("meld.max_range_mm", vis.range.max_range_mm, .unit = "mm", .range = closed(0, 1e6),
         .rule = "[0, 1e6]; 0 = mask by `meld.mask`",
         .meaning = "mask by range instead: keep what lies nearer (also where labelling starts); "
                    "needs the camera's fx and baseline",
         .about_default = "; derived from the rig when a run starts (4740 on the simulated "
                          "one); 0 in the thesis presets");
  SM_KEY("meld.proximity", vis.meld.proximity_px, .unit = "px", .range = closed(0, 254),
         .meaning = "p: gaps up to p tall are melded");
  SM_KEY("meld.variance", vis.meld.variance_levels, .unit = "levels", .range = closed(0, 255),
         .meaning = "v: the gap's two ends may differ by v (on `fixed` bins v / step bins; on "
                    "`depth` bins as many bins as cover v pixels at the mask's far end)");
  SM_KEY("planes.min_pixels", vis.planes.min_pixels, .unit = "px", .range = at_least(0),
         .meaning = "drop smaller objects", .about_default = "(0 in the thesis presets)");
  SM_KEY("planes.max_spread_px", vis.planes.max_spread_px, .unit = "px", .range = closed(0, 255),
         .meaning = "drop planes whose pixels' disparities spread (standard deviation) more than "
                    "this; 0 off (sub-pixel bins only; off because it costs the near walls, "
                    "docs/accuracy.md)");
  SM_CHOICE("distance.model", kDistanceNames, c.distance,
            .meaning = "Z = fx·B/(d + offset), the thesis's Table 3.3, or `table_mm`",
            .about_default = "(`thesis` in the thesis presets)");
  SM_KEY("distance.offset_px", c.disparity_offset_px, .unit = "px", .range = closed(-50, 50),
         .meaning = "d0 of the pinhole model (`stereomap fit-distance`)");
  SM_KEY("distance.table_mm", c.distance_table_mm, .unit = "mm",
         .rule = "1 to 255 ranges > 0, not rising",
         .meaning = "range of level 1, 2, … for `table`");
  SM_CHOICE("projection.scaling", kScalingNames, pr.scaling,
            .meaning = "X = (u − cx)·Z/fx, or the thesis's eq. 3.1–3.6",
            .about_default = "(`thesis` in the thesis presets)");
  SM_KEY("projection.min_range_mm", pr.min_range_mm, .unit = "mm", .range = closed_open(0, 1e6),
         .rule = "[0, max_range_mm)", .meaning = "nearer planes are dropped");
  SM_KEY("projection.max_range_mm", pr.max_range_mm, .unit = "mm", .range = open_closed(0, 1e6),
         .meaning = "farther planes are dropped",
         .about_default = "; derived from the rig when a run starts (4740 on the simulated "
                          "one)");
  SM_KEY("projection.free_range_mm", pr.free_range_mm, .unit = "mm", .range = closed(0, 1e6),
         .rule = "[0, max_range_mm]",
         .meaning = "columns with no plane carve free space this far (the overlay's free rays)",
         .about_default = "(0 in the thesis presets)");
  SM_KEY("projection.free_ray_spacing_mm", pr.free_ray_spacing_mm, .unit = "mm",
         .range = open_closed(0, 1000), .meaning = "the free rays' spacing");
  SM_KEY("projection.min_plane_height_mm", pr.min_plane_height_mm, .unit = "mm",
         .range = closed(0, 10000),
         .meaning = "drop planes shorter than this at their range (rows · Z / fy); 0 off");
  SM_KEY("window.enabled", w.enabled,
         .meaning = "derive D and the far ranges from the rig (\"Rig-aware defaults\")",
         .about_default = "(false in the thesis presets)");
  SM_KEY("window.near_mm", w.near_mm, .unit = "mm", .range = open_closed(0, 1e6),
         .meaning = "nearest range to see");
  SM_KEY("window.max_disparity_cap", w.max_disparity_cap, .range = closed(16, 255),
         .meaning = "largest D derived (matching time grows with D + 1, the candidates 0..D, in "
                    "steps of 16: 127 is 128 candidates, as OpenCV's numDisparities = 128)");
  SM_KEY("window.disparity_error_px", w.disparity_error_px, .unit = "px",
         .range = open_closed(0, 4), .meaning = "the matcher's typical disparity error");
  SM_KEY("window.depth_error_mm", w.depth_error_mm, .unit = "mm", .range = open_closed(0, 10000),
         .meaning = "the depth error worth mapping with");
  SM_KEY("window.far_cap_mm", w.far_cap_mm, .unit = "mm", .range = open_closed(0, 1e6),
         .meaning = "never map farther");
  SM_KEY("grid.resolution_mm", c.grid.resolution_mm, .unit = "mm", .range = closed(10, 1000),
         .meaning = "cell side (the thesis: 100)");
  SM_KEY("overlay.enabled", c.overlay, .meaning = "log-odds occupancy (thesis §5.2.1)",
         .about_default = "(false in the thesis presets)");
  SM_KEY("overlay.hit_probability", oc.hit_probability, .range = open(0.5, 1),
         .meaning = "inverse sensor model: a cell with a detection");
  SM_KEY("overlay.miss_probability", oc.miss_probability, .range = open(0, 0.5),
         .meaning = "a cell a free ray crosses");
  SM_KEY("overlay.min_probability", oc.min_probability, .range = open(0, 0.5),
         .rule = "(0, miss_probability]", .meaning = "clamping, so that a cell can change again");
  SM_KEY("overlay.max_probability", oc.max_probability, .range = open(0.5, 1),
         .rule = "[hit_probability, 1)", .meaning = "clamping");
  SM_KEY("sonar.cone_deg", so.cone_deg, .unit = "°", .range = open_closed(0, 120),
         .meaning = "the sonar baseline's cone (its certainty grid, sonar.pgm)");
  SM_KEY("sonar.min_range_mm", so.min_range_mm, .unit = "mm", .range = closed_open(0, 20000),
         .rule = "[0, max_range_mm)", .meaning = "nearer echoes are ignored");
  SM_KEY("sonar.max_range_mm", so.max_range_mm, .unit = "mm", .range = open_closed(0, 20000),
         .meaning = "farther echoes are ignored");
  SM_KEY("sonar.range_tolerance_mm", so.range_tolerance_mm, .unit = "mm",
         .range = open_closed(0, 1000), .meaning = "the occupied arc's depth");
  SM_KEY("mount.yaw_deg", c.mount_yaw_deg, .unit = "°",
         .meaning = "override the input's mount: yaw (0 forward, 90 left)",
         .about_default = "from the input");
  SM_KEY("mount.offset_x_mm", c.mount_offset_x_mm, .unit = "mm",
         .meaning = "the camera ahead of the robot's centre", .about_default = "from the input");
  SM_KEY("mount.offset_y_mm", c.mount_offset_y_mm, .unit = "mm",
         .meaning = "the camera left of the robot's centre", .about_default = "from the input");
  SM_KEY("mount.height_mm", c.mount_height_mm, .unit = "mm", .range = at_least(0),
         .meaning = "the camera above the floor", .about_default = "from the input");
  // Any finite tilt reads back: the settings record the input's mount, and only floor removal
  // needs the camera to look forward of the vertical (its own check names the key).
  SM_KEY("mount.tilt_deg", c.mount_tilt_deg, .unit = "°",
         .rule = "finite; (-90, 90) with floor removal on",
         .meaning = "the camera pitched down", .about_default = "from the input");
  if (v.wants_camera(cam)) {
    SM_KEY("camera.fx", cam.fx, .unit = "px", .range = above(0),
           .meaning = "for inputs with no calibration (a pair, a video): focal length; the "
                      "section replaces the input's calibration and needs fx, cx, cy, baseline_mm",
           .about_default = "from the input");
    SM_KEY("camera.fy", cam.fy, .unit = "px", .range = above(0),  // the reader: fx when not given
           .meaning = "vertical focal length", .about_default = "fx");
    SM_KEY("camera.cx", cam.cx, .unit = "px", .meaning = "principal point",
           .about_default = "from the input");
    SM_KEY("camera.cy", cam.cy, .unit = "px", .meaning = "principal point",
           .about_default = "from the input");
    SM_KEY("camera.baseline_mm", cam.baseline_mm, .unit = "mm", .range = above(0),
           .meaning = "baseline", .about_default = "from the input");
  }
  SM_KEY("checkpoint_every_frames", c.checkpoint_every_frames, .unit = "frames",
         .range = closed(1, 100000),
         .meaning = "how often the whole-run maps are rewritten (each file written to a temporary "
                    "file, fsync()ed, renamed, and its folder fsync()ed)");
  SM_KEY("cd_sync_every_frames", c.cd_sync_every_frames, .unit = "frames",
         .range = closed(-1, 100000),
         .meaning = "how often map.cd is fsync()ed, so that a power cut cannot lose frames "
                    "reported written: 0 = at every checkpoint and at the end (before the "
                    "checkpoint's maps, so no map on disk shows a frame that map.cd could lose), "
                    "N = every N frames as well, -1 = only when it is closed. Cost: "
                    "docs/performance.md, \"Durability\"");
  SM_KEY("thumbnails_every_frames", c.thumbnails_every_frames, .unit = "frames",
         .range = closed(0, 100000),
         .meaning = "save the left image and the disparity of frames 0, N, 2N, … as 320 px "
                    "thumbnails in `OUTDIR/thumbs` for the viewer (`run --save-thumbnails[=N]` "
                    "sets it); 0 = none. Off by default: 14–22 KB a frame, 10–85 times map.cd, and "
                    "about 9 % more CPU on the simulated corridor (docs/formats.md#thumbnails)");
#undef SM_KEY
#undef SM_CHOICE
  return Status::ok();
}

// The keys declare_keys names, as the reader's lists of known keys: per section (a path's
// parent, "" for the top level) its children in order, sections included.
class Keys {
 public:
  static const Keys& all() {
    static const Keys k = [] {
      Keys keys;
      PipelineConfig c;
      c.camera.use = true;
      (void)declare_keys(keys, c);
      return keys;
    }();
    return k;
  }
  template <typename T>
  Status value(const char* path, T&, const Doc&) { return add(path); }
  template <typename E>
  Status choice(const char* path, const Names<E>&, E&, const Doc&) { return add(path); }
  Status matcher_kind(const char* path, stereo::MatcherKind&, const Doc&) { return add(path); }
  Status matcher_preset(const char* path, const Doc&) { return add(path); }
  bool wants_camera(const CameraOverride&) const { return true; }

  /// The known children of `section`, or null when it is not a section.
  [[nodiscard]] const std::vector<std::string>* children(const std::string& section) const {
    auto it = children_.find(section);
    return it == children_.end() ? nullptr : &it->second;
  }

 private:
  Status add(const std::string& path) {
    std::string parent, name = path;
    for (std::size_t dot = path.rfind('.'); dot != std::string::npos; dot = std::string::npos) {
      parent = path.substr(0, dot);
      name = path.substr(dot + 1);
      (void)add(parent);  // the section is a key of its own parent
    }
    auto& list = children_[parent];
    if (std::find(list.begin(), list.end(), name) == list.end()) list.push_back(name);
    return Status::ok();
  }
  std::map<std::string, std::vector<std::string>> children_;
};

// Reads every declared key present in the YAML document into the config.
class Reader {
 public:
  Reader(const std::string& file, const YAML::Node& root) : file_(file), root_(root) {}

  Status fail(const std::string& field, const std::string& what) const {
    return Status::error(file_ + ": " + field + ": " + what);
  }

  /// Fails on the first key the format does not know, and on a section that is not a mapping.
  Status check_keys() const { return check_keys(root_, ""); }

  /// The node at `path` (dotted), or an undefined node.
  [[nodiscard]] YAML::Node at(const std::string& path) const {
    // reset(), not `=`: assigning to a YAML::Node writes into the node it refers to.
    YAML::Node n;
    n.reset(root_);
    std::size_t from = 0;
    while (true) {
      const std::size_t dot = path.find('.', from);
      const std::string key = path.substr(from, dot == std::string::npos ? dot : dot - from);
      if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
      const YAML::Node child = static_cast<const YAML::Node&>(n)[key];
      if (!child || dot == std::string::npos) return child;
      n.reset(child);
      from = dot + 1;
    }
  }
  [[nodiscard]] bool has(const std::string& path) const { return static_cast<bool>(at(path)); }

  // A given value is read into `dst` and checked against the declared range.
  template <typename T>
  Status value(const char* path, T& dst, const Doc& doc = {}) const {
    const YAML::Node v = at(path);
    if (!v) return Status::ok();
    try {
      dst = v.as<T>();
    } catch (const YAML::Exception&) {
      return fail(path, "has the wrong type (" + describe<T>() + " expected)");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(dst)) return fail(path, "must be a finite number");
    }
    if constexpr (std::is_same_v<T, std::vector<double>>) {
      for (double d : dst) {
        if (!std::isfinite(d)) return fail(path, "must be finite numbers");
      }
    }
    if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      if (Status st = check_in(path, dst, doc.range); !st) {
        return Status::error(file_ + ": " + st.message());
      }
    }
    return Status::ok();
  }
  Status value(const char* path, std::optional<double>& dst, const Doc& doc) const {
    if (!has(path)) return Status::ok();
    double v = 0;
    STEREOMAP_RETURN_IF_ERROR(value(path, v, doc));
    dst = v;
    return Status::ok();
  }
  // A key whose text names one of `names`; the message lists them.
  template <typename E>
  Status choice(const char* path, const Names<E>& names, E& dst, const Doc&) const {
    std::string text;
    STEREOMAP_RETURN_IF_ERROR(value(path, text));
    if (text.empty()) return Status::ok();
    std::string list;
    for (const auto& [name, value] : names) {
      if (text == name) {
        dst = value;
        return Status::ok();
      }
      list += (list.empty() ? "" : ", ") + std::string(name);
    }
    return fail(path, "'" + field_text(text) + "': must be one of " + list);
  }
  Status matcher_kind(const char* path, stereo::MatcherKind& dst, const Doc&) const {
    std::string text;
    STEREOMAP_RETURN_IF_ERROR(value(path, text));
    if (text.empty()) return Status::ok();
    auto k = stereo::parse_matcher_kind(text);
    if (!k) return fail(path, k.status().message());
    dst = *k;
    return Status::ok();
  }
  Status matcher_preset(const char*, const Doc&) const { return Status::ok(); }  // apply_yaml's
  // The camera section replaces the calibration's numbers: all of fx, cx, cy, baseline_mm.
  bool wants_camera(CameraOverride& cam) const {
    if (!has("camera")) return false;
    cam.use = true;
    return true;
  }

 private:
  Status check_keys(const YAML::Node& node, const std::string& path) const {
    if (!node.IsMap()) return fail(path.empty() ? "(top level)" : path, "must be a mapping");
    const std::vector<std::string>& known = *Keys::all().children(path);
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      const std::string child = path.empty() ? key : path + "." + key;
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        if (child == "planes.hull") {
          // The hull never reached the map (a plane is drawn over its columns at one range,
          // which the hull does not change: identical maps measured, docs/configuration.md),
          // so `run` no longer takes it; `stereomap planes --hull` still computes it.
          return fail(child, "removed: the hull never changed the map (`stereomap planes "
                             "--hull` still computes it)");
        }
        std::string list;
        for (const std::string& s : known) list += (list.empty() ? "" : ", ") + s;
        return fail(path.empty() ? field_text(key) : path + "." + field_text(key),
                    "unknown key (known: " + list + ")");
      }
      if (Keys::all().children(child) != nullptr) {
        STEREOMAP_RETURN_IF_ERROR(check_keys(kv.second, child));
      }
    }
    return Status::ok();
  }

  template <typename T>
  static std::string describe() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
    else return "text";
  }
  std::string file_;
  YAML::Node root_;
};

// Writes every declared key into JSON, in the reader's names and units.
class Writer {
 public:
  explicit Writer(nlohmann::json& out) : out_(out) {}
  template <typename T>
  Status value(const char* path, const T& v, const Doc&) {
    at(path) = v;
    return Status::ok();
  }
  Status value(const char* path, const std::optional<double>& v, const Doc&) {
    if (v) at(path) = *v;
    return Status::ok();
  }
  template <typename E>
  Status choice(const char* path, const Names<E>& names, E v, const Doc&) {
    for (const auto& [name, value] : names) {
      if (value == v) at(path) = name;
    }
    return Status::ok();
  }
  Status matcher_kind(const char* path, stereo::MatcherKind k, const Doc&) {
    at(path) = std::string(stereo::to_string(k));
    return Status::ok();
  }
  Status matcher_preset(const char*, const Doc&) { return Status::ok(); }  // not a setting
  bool wants_camera(const CameraOverride& cam) const { return cam.use; }

 private:
  nlohmann::json& at(const std::string& path) {
    nlohmann::json* j = &out_;
    std::size_t from = 0;
    for (std::size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.', from)) {
      j = &(*j)[path.substr(from, dot - from)];
      from = dot + 1;
    }
    return (*j)[path.substr(from)];
  }
  nlohmann::json& out_;
};

// Describes every declared key as docs/configuration.md's table shows it; the defaults are the
// values of the config it walks (the `default` preset).
class Documenter {
 public:
  template <typename T>
  Status value(const char* path, const T& v, const Doc& doc) {
    KeyDoc& k = add(path, doc);
    if constexpr (std::is_same_v<T, bool>) {
      k.type = "true or false";
      k.default_value = with_default(v ? "true" : "false", doc);
    } else if constexpr (std::is_integral_v<T>) {
      k.type = "integer";
      k.integer = true;
      k.numeric_range = doc.range;
      k.default_value = with_default(std::to_string(v), doc);
    } else if constexpr (std::is_floating_point_v<T>) {
      k.type = "number";
      k.numeric_range = doc.range;
      k.default_value = with_default(number_text(v), doc);
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      k.type = "number";
      k.numeric_range = doc.range;
      k.default_value = with_default(v ? number_text(*v) : "", doc);
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      k.type = "list of numbers";
      k.default_value = with_default("", doc);
    } else {
      k.type = "text";
      k.default_value = with_default("`" + v + "`", doc);
    }
    if (k.range.empty()) k.range = doc.range.text();
    if (k.range.empty() && k.type == "number") k.range = "finite";
    return Status::ok();
  }
  template <typename E>
  Status choice(const char* path, const Names<E>& names, E v, const Doc& doc) {
    std::vector<std::string> list;
    std::string current;
    for (const auto& [name, value] : names) {
      list.emplace_back(name);
      if (value == v) current = name;
    }
    return named(path, list, current, doc);
  }
  Status matcher_kind(const char* path, stereo::MatcherKind k, const Doc& doc) {
    return named(path, stereo::matcher_kind_names(), std::string(stereo::to_string(k)), doc);
  }
  Status matcher_preset(const char* path, const Doc& doc) {
    add(path, doc).type = "name";
    return Status::ok();
  }
  bool wants_camera(const CameraOverride&) const { return true; }
  std::vector<KeyDoc> keys;

 private:
  KeyDoc& add(const char* path, const Doc& doc) {
    KeyDoc& k = keys.emplace_back();
    k.key = path;
    k.unit = doc.unit;
    k.range = doc.rule;
    k.meaning = doc.meaning;
    return k;
  }
  Status named(const char* path, const std::vector<std::string>& names, const std::string& current,
               const Doc& doc) {
    KeyDoc& k = add(path, doc);
    k.type = "name";
    if (k.range.empty()) {
      for (const std::string& n : names) k.range += (k.range.empty() ? "`" : ", `") + n + "`";
    }
    k.default_value = with_default("`" + current + "`", doc);
    return Status::ok();
  }
  // The value, then Doc::about_default: after it when that starts with '(' or ';', else alone
  // (a value that is only a placeholder, such as a camera's 0 or an unset mount override).
  static std::string with_default(const std::string& value, const Doc& doc) {
    const std::string about = doc.about_default;
    if (about.empty()) return value;
    if (about[0] == ';') return value + about;
    if (about[0] == '(') return value + " " + about;
    return about;
  }
};

Status apply_yaml(const YAML::Node& root, const Reader& r, PipelineConfig& c) {
  STEREOMAP_RETURN_IF_ERROR(r.check_keys());
  // matcher.preset first: it sets every matcher field, which the other matcher keys then change.
  std::string preset_name;
  STEREOMAP_RETURN_IF_ERROR(r.value("matcher.preset", preset_name));
  if (!preset_name.empty()) {
    auto p = stereo::apply_matcher_preset(preset_name, c.matcher);
    if (!p) return r.fail("matcher.preset", p.status().message());
    c.matcher = *p;
  }
  STEREOMAP_RETURN_IF_ERROR(declare_keys(r, c));
  // What the reader does beyond setting fields: a D or a far range given explicitly is no longer
  // derived from the rig (window.*), and labelling starts where masking stops (levels below the
  // mask are gone anyway) whenever the meld section is given.
  if (r.has("matcher.max_disparity")) c.window.derive_max_disparity = false;
  if (r.has("meld.max_range_mm")) c.window.derive_mask_range = false;
  if (r.has("projection.max_range_mm")) c.window.derive_projection_range = false;
  if (root["meld"]) c.vision.labels.min_level = c.vision.meld.mask_level;
  if (r.has("camera")) {
    for (const char* key : {"fx", "cx", "cy", "baseline_mm"}) {
      if (!r.has(std::string("camera.") + key)) {
        return r.fail(std::string("camera.") + key,
                      "missing (camera needs fx, cx, cy, baseline_mm)");
      }
    }
    if (!r.has("camera.fy")) c.camera.fy = c.camera.fx;
  }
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

std::optional<PresetName> resolve_preset_name(std::string_view given) {
  for (const std::string& n : preset_names()) {
    if (given == n) return PresetName{n, ""};
  }
  // The names `planes` (its vision presets) and `disparity` (its matcher preset) took before.
  static const std::pair<std::string_view, std::string_view> kOld[] = {
      {"corridor", "thesis-corridor"}, {"lowlight", "thesis-lowlight"},
      {"open-area", "thesis-open-area"}, {"thesis", "thesis-corridor"}};
  for (const auto& [old_name, name] : kOld) {
    if (given == old_name) {
      return PresetName{std::string(name), "--preset " + std::string(old_name) +
                                               " is an old name (still accepted): use " +
                                               std::string(name) + ", as every command does"};
    }
  }
  return std::nullopt;
}

namespace {

Expected<PipelineConfig> parse_root(YAML::Node root, const std::string& name) {
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  const Reader r(name, root);
  std::string preset_name = "default";
  if (root.IsMap() && root["preset"]) STEREOMAP_RETURN_IF_ERROR(r.value("preset", preset_name));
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

Expected<YAML::Node> load_yaml(const std::string& yaml_text, const std::string& name) {
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Status::error(name + ": not valid YAML (line " + std::to_string(e.mark.line + 1) + ")");
  }
}

// A setting's key path as a one-key document: "a.b.c" and `value` give {a: {b: {c: value}}}.
YAML::Node one_key_document(const std::string& key, const YAML::Node& value) {
  YAML::Node root(YAML::NodeType::Map);
  YAML::Node n = root;
  std::size_t from = 0;
  for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', from)) {
    YAML::Node child(YAML::NodeType::Map);
    n[key.substr(from, dot - from)] = child;
    n.reset(child);
    from = dot + 1;
  }
  n[key.substr(from)] = value;
  return root;
}

// Over `base`, every key of `over` (mappings merged key by key, anything else replaced).
YAML::Node merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key] ? merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

}  // namespace

Expected<PipelineConfig> parse_config(const std::string& yaml_text, const std::string& name) {
  auto root = load_yaml(yaml_text, name);
  if (!root) return root.status();
  return parse_root(*root, name);
}

Expected<KeySetting> parse_key_setting(std::string_view text) {
  const std::string source = "--set " + field_text(std::string(text));
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return Status::error(source + ": must be KEY=VALUE");
  }
  KeySetting s{std::string(text.substr(0, eq)), std::string(text.substr(eq + 1))};
  STEREOMAP_RETURN_IF_ERROR(check_key_setting(s, source));
  return s;
}

Status check_key_setting(const KeySetting& s, const std::string& source) {
  const auto fail = [&](const std::string& what) { return Status::error(source + ": " + what); };
  // The key: a known leaf (a section's keys are set one by one).
  const std::size_t dot = s.key.rfind('.');
  const std::string section = dot == std::string::npos ? "" : s.key.substr(0, dot);
  const std::string leaf = dot == std::string::npos ? s.key : s.key.substr(dot + 1);
  const std::vector<std::string>* known = Keys::all().children(section);
  if (known == nullptr || std::find(known->begin(), known->end(), leaf) == known->end()) {
    return fail(field_text(s.key) +
                ": unknown key (docs/configuration.md; `stereomap config --keys` lists them)");
  }
  if (const auto* children = Keys::all().children(s.key)) {
    std::string list;
    for (const std::string& c : *children) list += (list.empty() ? "" : ", ") + s.key + "." + c;
    return fail(s.key + " is a section: set its keys one by one (" + list + ")");
  }
  auto value = load_yaml(s.value, "the value");
  if (!value) return fail(value.status().message());
  if (value->IsNull()) return fail("needs a value");
  // Its value: the type and range the key takes, read as a file holding only this key would be.
  const Reader r(source, one_key_document(s.key, *value));
  PipelineConfig scratch;
  return declare_keys(r, scratch);
}

Expected<PipelineConfig> parse_config(const std::string& yaml_text, const std::string& name,
                                      const std::vector<KeySetting>& settings) {
  if (settings.empty()) return parse_config(yaml_text, name);
  auto root = load_yaml(yaml_text, name);
  if (!root) return root.status();
  YAML::Node merged = root->IsNull() ? YAML::Node(YAML::NodeType::Map) : *root;
  try {
    for (const KeySetting& s : settings) {
      auto value = load_yaml(s.value, "--set " + s.key);
      if (!value) return value.status();
      merged = merge(merged, one_key_document(s.key, *value));
    }
  } catch (const YAML::Exception& e) {
    return Status::error(name + ": not a configuration: a section is not a mapping (line " +
                         std::to_string(e.mark.line + 1) + ")");
  }
  return parse_root(merged, name + " with --set");
}

Expected<std::string> merge_config_text(const std::string& base, const std::string& over,
                                        const std::string& over_name) {
  auto b = load_yaml(base, "the configuration");
  if (!b) return b.status();
  auto o = load_yaml(over, over_name);
  if (!o) return o.status();
  try {
    YAML::Emitter out;
    out << merge(b->IsNull() ? YAML::Node(YAML::NodeType::Map) : *b, *o);
    return std::string(out.c_str());
  } catch (const YAML::Exception& e) {
    return Status::error(over_name + ": " + e.what());
  }
}

Expected<PipelineConfig> load_config(const std::filesystem::path& path,
                                     const std::vector<KeySetting>& settings) {
  STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  auto text = read_file(path, kMaxSettingsFileBytes, "a configuration");
  if (!text) return text.status();
  return parse_config(*text, path.string(), settings);
}

Expected<PipelineConfig> load_config(const std::filesystem::path& path) {
  return load_config(path, {});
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

nlohmann::json to_json(const PipelineConfig& config, const Mount& mount) {
  // The mount the run used (the input's, with the config's overrides), so that the settings alone
  // reproduce the run (`run --config`, docs/configuration.md). `camera` only when the config gave
  // one: it replaces the input's own calibration (rig_json() records the camera used).
  PipelineConfig c = config;
  c.mount_yaw_deg = rad_to_deg(mount.yaw_rad);
  c.mount_offset_x_mm = mount.offset_x_mm;
  c.mount_offset_y_mm = mount.offset_y_mm;
  c.mount_height_mm = mount.height_mm;
  c.mount_tilt_deg = rad_to_deg(mount.tilt_rad);
  nlohmann::json j = nlohmann::json::object();
  Writer w(j);
  (void)declare_keys(w, c);
  return j;
}

nlohmann::json rig_json(const StereoRig& rig) {
  const Intrinsics& in = rig.intrinsics;
  return {{"fx", in.fx}, {"fy", in.fy}, {"cx", in.cx}, {"cy", in.cy}, {"width", in.width},
          {"height", in.height}, {"baseline_mm", rig.baseline_mm}};
}

CameraFov field_of_view(const PipelineConfig& config, const StereoRig& rig, const Mount& mount) {
  const Intrinsics& in = rig.intrinsics;
  return {rad_to_deg(mount.yaw_rad), in.fx > 0 ? rad_to_deg(2 * std::atan(in.width / (2 * in.fx))) : 0.0,
          config.projection.max_range_mm};
}

std::vector<KeyDoc> key_docs() {
  auto c = preset("default");
  Documenter d;
  (void)declare_keys(d, *c);
  return std::move(d.keys);
}

std::string key_table_markdown() {
  auto cell = [](const std::string& text) {
    std::string out;
    for (char ch : text) {
      if (ch == '|') out += '\\';
      out += ch;
    }
    return out;
  };
  std::string t = "| key | type | unit | range | default (`default` preset) | meaning |\n"
                  "|---|---|---|---|---|---|\n";
  for (const KeyDoc& k : key_docs()) {
    t += "| `" + k.key + "` | " + cell(k.type) + " | " + cell(k.unit) + " | " + cell(k.range) +
         " | " + cell(k.default_value) + " | " + cell(k.meaning) + " |\n";
  }
  return t;
}

nlohmann::json to_json(const KeyDoc& k) {
  nlohmann::json j = {{"key", k.key}, {"type", k.type}, {"unit", k.unit}, {"range", k.range},
                      {"default", k.default_value}, {"meaning", k.meaning}};
  const Range& r = k.numeric_range;
  if (std::isfinite(r.lo)) j[r.lo_open ? "above" : "min"] = r.lo;
  if (std::isfinite(r.hi)) j[r.hi_open ? "below" : "max"] = r.hi;
  return j;
}

nlohmann::json to_json(const CameraFov& fov) {
  return {{"mount_yaw_deg", fov.mount_yaw_deg}, {"hfov_deg", fov.hfov_deg},
          {"range_mm", fov.range_mm}};
}

}  // namespace stereomap::pipeline
