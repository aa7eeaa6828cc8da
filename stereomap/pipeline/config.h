#pragma once
// Everything `stereomap run` needs to know, in one struct: matcher, vision stages, distance
// model, projection, grid and overlay settings. Presets by name; a YAML file overrides a preset
// field by field (docs/configuration.md lists every key with its unit, range and default).

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/range.h"
#include "stereomap/core/status.h"
#include "stereomap/mapping/distance.h"
#include "stereomap/mapping/grid.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/projection.h"
#include "stereomap/mapping/sonar.h"
#include "stereomap/stereo/matcher.h"
#include "stereomap/vision/vision_stages.h"

namespace stereomap::pipeline {

/// Which distance model turns disparity levels into ranges.
enum class DistanceSource {
  kPinhole,      ///< Z = fx·B / (d + offset), fx and B from the calibration
  kThesisTable,  ///< the thesis's empirical Table 3.3 (feet per level, converted to mm)
  kUserTable,    ///< `distance.table_mm` from the config
};

/// Camera numbers for inputs that carry no calibration (a single pair, a video). Overrides the
/// input's own calibration when `use` is set.
struct CameraOverride {
  bool use = false;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels of the rectified images
  double baseline_mm = 0;
};

/// What the `default` preset asks of any rig, in millimetres: the matcher's D and the ranges
/// mapped are derived from it and the rig's fx·B by derive_for_rig (Pipeline::create calls it)
/// unless the user set them. Formulas in docs/configuration.md#rig-aware-defaults.
struct RangeWindow {
  bool enabled = false;            ///< the default preset: true; the thesis presets: false
  /// Nearest range to see: D = ceil(fx·B / near_mm − d0), at most max_disparity_cap. mm, > 0.
  double near_mm = 470.0;
  /// [16, 255]: matching time grows with D, in steps of 16 candidates (the matcher's vectors):
  /// 127 searches 0..127, 128 candidates as OpenCV's numDisparities = 128; 128 would search a
  /// whole vector of 16 more for one level.
  int max_disparity_cap = 127;
  /// The matcher's typical disparity error and the depth error worth mapping with: ranges are
  /// kept out to Z = sqrt(depth_error_mm · fx·B / disparity_error_px), where an error of
  /// disparity_error_px moves a point by depth_error_mm. px (0, 4]; mm (0, 10000].
  double disparity_error_px = 0.25;
  double depth_error_mm = 250.0;
  double far_cap_mm = 40000.0;     ///< and never farther; mm, (0, 1e6]
  /// False once matcher.max_disparity is set explicitly: parse_config and `run --max-disparity`
  /// clear it; code that sets D (or a range below) on a preset clears its flag likewise.
  bool derive_max_disparity = true;
  bool derive_mask_range = true;        ///< false once meld.max_range_mm is set explicitly
  bool derive_projection_range = true;  ///< false once projection.max_range_mm is set
  /// What derive_for_rig set and why, for summary.json; empty before.
  std::vector<std::string> derived;
};

struct PipelineConfig {
  std::string preset = "default";  ///< the preset the fields started from
  stereo::MatcherOptions matcher;
  vision::VisionOptions vision;
  DistanceSource distance = DistanceSource::kPinhole;
  double disparity_offset_px = 0.0;   ///< d0 of the pinhole model; [-50, 50]
  std::vector<double> distance_table_mm;  ///< kUserTable: range of level 1, 2, …
  mapping::ProjectionOptions projection;
  mapping::GridGeometry grid;
  /// The probabilistic overlay (thesis §5.2.1). Off: `.cd` probabilities are 1.0000 and
  /// map.pgm holds the detections only, as the thesis's maps.
  bool overlay = true;
  mapping::OccupancyOptions occupancy;
  mapping::SonarOptions sonar;
  /// Overrides of the input's mount (each field separately; nullopt = from the input).
  std::optional<double> mount_yaw_deg, mount_offset_x_mm, mount_offset_y_mm, mount_height_mm,
      mount_tilt_deg;
  CameraOverride camera;
  RangeWindow window;
  /// Rewrite the whole-run maps every this many frames, so a killed run still leaves a map of
  /// what it processed; [1, 100000].
  int checkpoint_every_frames = 50;
  /// How often map.cd is fsync()ed (forced to the disk, so that a power cut cannot lose frames
  /// reported written): 0 = at every checkpoint and at the end; N > 0 = every N frames as well;
  /// -1 = only when it is closed. Checkpoint files are always fsync()ed. [-1, 100000].
  int cd_sync_every_frames = 0;
  /// Save the left image and the disparity of every this many frames as small files in
  /// OUTDIR/thumbs, for the viewer (pipeline/thumbnails.h); 0 = none. Off by default: 14 KB a
  /// frame on the simulated corridor (85 times map.cd's bytes), 22 KB on KITTI's frames (31
  /// times), and 9 % more CPU (docs/formats.md, "Thumbnails"). [0, 100000].
  int thumbnails_every_frames = 0;
};

/// "default" (our improvements: floor removal, pinhole distances, overlay), "thesis-corridor",
/// "thesis-lowlight", "thesis-open-area" (Tables 4.1–4.4).
std::vector<std::string> preset_names();
Expected<PipelineConfig> preset(const std::string& name);

/// A preset name as the commands take it (`run`, `ros`, `planes`, `disparity`): one of
/// preset_names(), or a name `planes` or `disparity` took before every command used those
/// (`corridor`, `lowlight`, `open-area`; `thesis`, the thesis-corridor matcher), with the line
/// to print for it; nullopt for an unknown name.
struct PresetName {
  std::string name;         ///< one of preset_names()
  std::string deprecation;  ///< empty for a current name
};
std::optional<PresetName> resolve_preset_name(std::string_view given);

/// Reads a YAML config: `preset:` (default "default") gives the starting values and every
/// other key overrides one field. Unknown keys are errors (a typo must not be ignored).
Expected<PipelineConfig> load_config(const std::filesystem::path& path);
/// The same from YAML text (`name` is used in messages).
Expected<PipelineConfig> parse_config(const std::string& yaml_text, const std::string& name);

/// `--set KEY=VALUE`: one configuration key (dotted, as docs/configuration.md names it) and its
/// value as YAML text ("40", "bt", "[2000, 1000]").
struct KeySetting {
  std::string key;
  std::string value;
};
/// Reads "KEY=VALUE", checking that KEY is a key (not a section) and VALUE has its type and
/// range; errors start with "--set KEY=VALUE: ". Rules between keys (p1 < p2) are checked once
/// the whole configuration is read.
Expected<KeySetting> parse_key_setting(std::string_view text);
/// The same checks of a setting made otherwise (`run --max-disparity N` is
/// matcher.max_disparity=N); errors start with `source` + ": ".
Status check_key_setting(const KeySetting& setting, const std::string& source);
/// The configuration `yaml_text` with each setting applied over it, in order, as if written in
/// it: a setting's key replaces the file's, its section's other keys stay. `name` + " with
/// --set" names it in messages.
Expected<PipelineConfig> parse_config(const std::string& yaml_text, const std::string& name,
                                      const std::vector<KeySetting>& settings);
Expected<PipelineConfig> load_config(const std::filesystem::path& path,
                                     const std::vector<KeySetting>& settings);

/// `over` (a configuration's YAML text, e.g. a ROS node's private parameters) over `base`, key
/// by key (sections merged, anything else replaced), as YAML text for parse_config.
Expected<std::string> merge_config_text(const std::string& base, const std::string& over,
                                        const std::string& over_name);

/// Checks every field through the stages' own validate().
Status validate(const PipelineConfig& config);

/// With config.window enabled: sets matcher.max_disparity (unless set explicitly) and the far
/// range of the range mask and of the projection (unless set) from the rig's fx·B, and records
/// each in window.derived. Fails, naming the keys and the rig's numbers, when the window is
/// empty: the nearest range D sees lies beyond the farthest range mapped.
Status derive_for_rig(PipelineConfig& config, const StereoRig& rig);

/// The mount after applying the config's overrides to the input's mount.
Mount effective_mount(const PipelineConfig& config, const Mount& from_input);

/// The settings as JSON for summary.json's `settings`: every configuration key, with the mount
/// the run used, so that it reads back (`run --config`) into the same run.
nlohmann::json to_json(const PipelineConfig& config, const Mount& mount);
/// The rectified camera a run used, for summary.json's `rig`: fx, fy, cx, cy, width, height (px),
/// baseline_mm.
nlohmann::json rig_json(const StereoRig& rig);

/// One configuration key as docs/configuration.md's table shows it (`stereomap config --keys`),
/// made from its declaration in config.cpp: the same list the reader, the validation of a given
/// value against its range and summary.json's settings come from.
struct KeyDoc {
  std::string key;            ///< dotted path: "matcher.sgm.p1"
  std::string type;           ///< "integer", "number", "true or false", "name", "text", "list of numbers"
  std::string unit;           ///< "mm", "px", … or empty
  std::string range;          ///< the values taken, in words: "[1, 255]", "`none`, `background`"
  Range numeric_range;        ///< a number's bounds, which the reader checks (unbounded otherwise)
  bool integer = false;
  std::string default_value;  ///< in the `default` preset, with where it comes from
  std::string meaning;
};
/// Every key, in the order the reader applies them.
std::vector<KeyDoc> key_docs();
/// docs/configuration.md's table of keys (Markdown, one row per key).
std::string key_table_markdown();
nlohmann::json to_json(const KeyDoc& key);

/// The camera's field of view (core/geometry.h): the mount's yaw, 2·atan(width / 2·fx), and
/// projection.max_range_mm as the range.
CameraFov field_of_view(const PipelineConfig& config, const StereoRig& rig, const Mount& mount);
nlohmann::json to_json(const CameraFov& fov);

}  // namespace stereomap::pipeline
