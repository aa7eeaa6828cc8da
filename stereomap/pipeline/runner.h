#pragma once
// `stereomap run`'s loop: streams frames from a source (read ahead on a second thread), maps
// them with a Pipeline, and hands each to the run's sinks (sinks.h), which write the run
// folder: map.cd appended and flushed frame by frame, the whole-run maps rewritten atomically
// every few frames and at the end, summary.json last. An interrupted or failing run keeps every
// finished frame and a valid map of them.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "stereomap/io/frame_source.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/mapping/sonar.h"
#include "stereomap/pipeline/pipeline.h"
#include "stereomap/pipeline/sinks.h"
#include "stereomap/pipeline/timing.h"

namespace stereomap::pipeline {

/// What to do with a frame that cannot be read or mapped.
enum class BadFramePolicy {
  kSkip,  ///< report it (with its index) and go on
  kStop,  ///< stop the run (`--strict`); what was written stays
};

struct RunOptions {
  std::filesystem::path outdir;
  BadFramePolicy bad_frames = BadFramePolicy::kSkip;
  bool realtime = false;      ///< pace frames at the input's clock
  long max_frames = -1;       ///< stop after this many frames; < 0 = all
  std::size_t read_ahead = 4; ///< frames decoded ahead on the reader thread
  std::optional<std::filesystem::path> debug_dir;  ///< stage pictures of `debug_frames`
  std::set<long> debug_frames{0};
  std::optional<std::filesystem::path> ground_truth;  ///< a data set's gt/ to copy into outdir/gt
  std::string input_name;     ///< for summary.json
  /// The sonar ring the input's readings come from; empty = the Pioneer P2-AT8's.
  std::vector<mapping::SonarSensor> sonar_ring;
  /// Set from another thread (a signal handler) to stop after the current frame; a wait for
  /// the next frame (or for --realtime pacing) notices it within 50 ms.
  const std::atomic<bool>* stop = nullptr;
  /// The caller's outputs (not owned), each handed every frame after the run's own sinks
  /// (map.cd, sonar, maps, debug images, thumbnails): the live viewer, the bag, the MQTT
  /// publisher, the live ROS node's topics.
  std::vector<FrameSink*> sinks;
  /// Called on the run's thread about every 20 ms while it waits for the next frame (the live
  /// ROS node publishes its map at a set rate from here, where the grids are not changing).
  std::function<void()> on_idle;
  /// Called with each skipped frame's message (the CLI prints it).
  std::function<void(const std::string&)> on_warning;
  bool progress = true;       ///< a progress line, when stderr is a terminal
};

struct RunSummary {
  long frames = 0;          ///< frames mapped
  long skipped = 0;         ///< bad frames skipped
  bool interrupted = false; ///< stopped by `stop`
  /// A read was still blocked at the end (a stop during a hung read): its thread still uses
  /// the source, which must then live until the process exits.
  bool reader_left_running = false;
  double seconds = 0.0;     ///< wall time of the loop
  double fps = 0.0;
  double bytes_per_frame = 0.0;
  double objects_per_frame = 0.0;
  bool sonar = false;       ///< the input had sonar (sonar.sd and sonar.pgm written)
  std::map<std::string, TimingSummary> stages;
  nlohmann::json json;      ///< what summary.json holds
};

/// Runs `pipeline` over `source`, writing into options.outdir (created if missing). Fails
/// before writing anything when the folder cannot be made; a bad frame with kStop fails the
/// run after everything so far is safely written.
Expected<RunSummary> run(Pipeline& pipeline, io::FrameSource& source, const RunOptions& options);

}  // namespace stereomap::pipeline
