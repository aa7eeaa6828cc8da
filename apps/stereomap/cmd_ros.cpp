// `stereomap ros -o OUTDIR [--config FILE] [options] [NAME:=VALUE ...]`: the live ROS 1 node
// (stereomap/ros/live_node.h, docs/ros.md). This file parses options and handles SIGINT and
// SIGTERM, which end the node with its run folder written, as they end `run`. Built in every
// build, so that `ros --help` is the same everywhere; without ROS it says so in one line.

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/stereomap/command.h"
#include "apps/stereomap/run_report.h"
#include "stereomap/core/stderr_lock.h"
#include "stereomap/pipeline/config.h"
#include "stereomap/ros/live_node.h"

namespace stereomap::cli {
namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT/SIGTERM

extern "C" void on_ros_stop_signal(int) { g_stop.store(true); }

struct RosArgs {
  ros::LiveNodeOptions node;
  std::vector<std::string> ros_args;  ///< NAME:=VALUE, as roscpp takes them
  bool quiet = false;
};

Status ros_command(RosArgs& a) {
  for (const std::string& arg : a.ros_args) {
    const auto at = arg.find(":=");
    if (at == std::string::npos || at == 0) {
      return Status::error(arg + ": not NAME:=VALUE (a remapping, or _KEY:=VALUE for a parameter)");
    }
    a.node.ros.remappings.emplace_back(arg.substr(0, at), arg.substr(at + 2));
  }
  a.node.stop = &g_stop;
  a.node.log = [](const std::string& line) { print_stderr_line("stereomap ros: " + line); };

  struct sigaction sa {};
  sa.sa_handler = on_ros_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

#if STEREOMAP_HAVE_ROS
  auto summary = ros::run_live_node(a.node);
#else
  Expected<pipeline::RunSummary> summary = Status::error(
      "this stereomap was built without ROS (Debian's ROS packages were not found when it was "
      "configured; docs/ros.md)");
#endif
  if (!summary) return summary.status();
  if (!a.quiet && summary->frames + summary->skipped > 0) {
    print_summary(*summary, a.node.outdir.string());
    if (summary->json.contains("ros")) {
      const auto& r = summary->json["ros"];
      std::printf("dropped %ld frames; mapped at %.1f fps; published %ld maps, %ld map updates\n",
                  r["dropped_frames"].get<long>(), r["mapping_fps"].get<double>(),
                  r["maps_published"].get<long>(), r["map_updates_published"].get<long>());
    }
  }
  return Status::ok();
}

const CommandSpec kRos{
    "ros", "Map live from a running ROS 1 system: stereo topics in, /map and more out",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<RosArgs>();
      ros::LiveNodeOptions& n = a->node;
      ros::BagTopicOptions& t = n.ros.topics;
      sub.add_option("ros_args", a->ros_args,
                     "roscpp arguments: FROM:=TO remaps a topic, _KEY:=VALUE sets a private "
                     "parameter (the config's keys: _matcher/max_disparity:=64)")
          ->type_name("NAME:=VALUE");
      sub.add_option("-o,--output", n.outdir, "Output folder, as `run -o` (made if missing)")
          ->type_name("DIR")
          ->required();
      sub.add_option("--config", n.config, "YAML config (docs/configuration.md); ROS parameters "
                     "with the same keys override it")->type_name("FILE");
      sub.add_option("--preset", n.preset,
                     "default | thesis-corridor | thesis-lowlight | thesis-open-area")
          ->type_name("NAME")
          ->check(CLI::IsMember(pipeline::preset_names()))
          ->excludes("--config");
      sub.add_option("--left-topic", t.left_image,
                     "Left images: sensor_msgs/Image, or CompressedImage when it ends in /compressed")
          ->capture_default_str();
      sub.add_option("--right-topic", t.right_image, "Right images")->capture_default_str();
      sub.add_option("--left-info-topic", t.left_info, "Left CameraInfo")->capture_default_str();
      sub.add_option("--right-info-topic", t.right_info, "Right CameraInfo")->capture_default_str();
      sub.add_option("--odom-topic", t.odom, "nav_msgs/Odometry")->capture_default_str();
      sub.add_option("--tf-static-topic", t.tf_static, "The camera's mount: --base-frame -> the "
                     "left CameraInfo's frame")->capture_default_str();
      sub.add_option("--base-frame", t.base_frame, "The robot's frame on the floor")
          ->capture_default_str();
      sub.add_option("--map-rate-hz", n.map_rate_hz, "Publish /map at most this often (and at "
                     "every checkpoint)")->capture_default_str();
      sub.add_option("--queue-frames", n.queue_frames, "Frames waiting to be mapped; when mapping "
                     "falls behind, the oldest is dropped and counted")->capture_default_str();
      sub.add_option("--sync-queue", n.ros.sync_queue, "message_filters queue per image topic")
          ->capture_default_str();
      sub.add_option("--max-pair-interval-s", n.ros.max_pair_interval_s,
                     "Left and right stamps further apart are never a pair")->capture_default_str();
      sub.add_option("--camera-info-wait-s", n.camera_info_wait_s, "Images without the CameraInfo "
                     "pair for this long: an error")->capture_default_str();
      sub.add_option("--tf-static-wait-s", n.tf_static_wait_s, "How long to wait for the mount "
                     "on /tf_static after the CameraInfo")->capture_default_str();
      sub.add_flag("--strict", n.strict, "Stop at the first bad frame instead of skipping it");
      sub.add_flag("-q,--quiet", a->quiet, "No summary at the end");
      return [a] { return ros_command(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(kRos);

}  // namespace
}  // namespace stereomap::cli
