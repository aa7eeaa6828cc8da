#pragma once
// `stereomap ros`: the live node of issue 17 (docs/ros.md). Frames come from a running ROS 1
// system (ros_connection.h) and are mapped by `run`'s own loop (pipeline::run), so the node
// writes the usual run folder with its checkpoints, and maps the same messages to the same map
// as `run RECORDING.bag`. It publishes /map (latched, at a set rate, and at every checkpoint),
// /map_updates (the cells each frame changed, between two /map), /path and /planes.

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

#include "stereomap/pipeline/runner.h"
#include "stereomap/ros/ros_connection.h"

namespace stereomap::ros {

struct LiveNodeOptions {
  RosConnectionOptions ros;             ///< topics in and out, message_filters settings
  std::filesystem::path outdir;         ///< the run folder, as `run -o`
  std::filesystem::path config;         ///< YAML config; empty = the preset alone
  std::string preset;                   ///< with no config file; empty = "default"
  double map_rate_hz = 2.0;             ///< /map at most this often while mapping; (0, 100]
  std::size_t queue_frames = 4;         ///< frames waiting to be mapped; past it the oldest is dropped; [1, 100000]
  double camera_info_wait_s = 5.0;      ///< images without both CameraInfo this long: an error; (0, 3600]
  double tf_static_wait_s = 1.0;        ///< after the CameraInfo, how long to wait for /tf_static's mount; [0, 3600]
  double log_every_s = 5.0;             ///< dropped frames are told at most this often; (0, 3600]
  bool strict = false;                  ///< stop at the first bad frame, as `run --strict`
  const std::atomic<bool>* stop = nullptr;  ///< set by SIGINT/SIGTERM: finish and write
  std::function<void(const std::string&)> log;  ///< one line, without the newline
};

/// Checks the options' ranges; messages name the flag.
Status validate(const LiveNodeOptions& options);

/// Connects, waits for the CameraInfo pair (and the mount on /tf_static), then maps every frame
/// until `stop`. Errors before mapping (no master, bad configuration, missing or unrectified
/// CameraInfo) are one line and nothing is written.
Expected<pipeline::RunSummary> run_live_node(const LiveNodeOptions& options);

}  // namespace stereomap::ros
