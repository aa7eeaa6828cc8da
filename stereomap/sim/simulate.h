#pragma once
// Writes a whole simulated data set (docs/dataset-format.md): renders every frame of the scene's
// path, logs poses and sonar, and writes the ground truth. Frames are written and flushed one
// by one, so an interrupted run leaves a readable data set of the frames done so far.

#include <cstdint>
#include <filesystem>
#include <functional>

#include "stereomap/core/status.h"
#include "stereomap/io/dataset.h"
#include "stereomap/sim/ground_truth.h"
#include "stereomap/sim/scene.h"
#include "stereomap/stereo/camera_calibration.h"

namespace stereomap::sim {

struct SimulateOptions {
  int max_frames = 0;          ///< 0 = the whole path; otherwise at most this many; >= 0
  std::uint64_t seed = 1;      ///< noise seed (sensor, sonar, odometry); same seed, same bytes
  io::OverwriteMode overwrite = io::OverwriteMode::kRefuse;
};

Status validate(const SimulateOptions& options);

struct SimulateStats {
  int frames = 0;
  double path_length_mm = 0.0;
  VisibilityStats visibility;
  double mean_exposure_ms = 0.0;
  double mean_gain = 0.0;
};

/// Called after each frame with (frames done, frames in total).
using SimulateProgress = std::function<void(int done, int total)>;

/// Simulates `scene` into `out_dir`.
Expected<SimulateStats> simulate_dataset(const Scene& scene, const SimulateOptions& options,
                                         const std::filesystem::path& out_dir,
                                         const SimulateProgress& progress = {});

/// The calibration a simulated rig amounts to (rectified, with the mount).
stereo::Calibration calibration_of(const CameraRig& camera);

}  // namespace stereomap::sim
