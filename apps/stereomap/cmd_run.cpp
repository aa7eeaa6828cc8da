// `stereomap run INPUT -o OUTDIR [--config FILE] [--preset NAME] [options]`: frames in, a map
// out. The pipeline, the input readers and the run loop live in stereomap/pipeline; this file
// parses options, handles Ctrl-C and the live viewer, and prints the summary.

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "apps/stereomap/command.h"
#include "apps/stereomap/config_option.h"
#include "apps/stereomap/fleet_cli.h"
#include "apps/stereomap/run_report.h"
#include "stereomap/core/stderr_lock.h"
#include "stereomap/core/cv_interop.h"
#include "stereomap/core/number_text.h"
#include "stereomap/pipeline/inputs.h"
#include "stereomap/pipeline/runner.h"
#include "stereomap/viewer/live_channel.h"
#include "stereomap/viewer/server.h"
#include "stereomap/io/thumbnail.h"
#include "stereomap/viewer/url_paths.h"
#include "stereomap/ros/bag_topics.h"
#if STEREOMAP_HAVE_ROS
#include "stereomap/ros/bag_input.h"
#include "stereomap/ros/bag_output.h"
#endif

#ifdef STEREOMAP_HAVE_MQTT
#include "stereomap/fleet/publisher.h"
#endif

namespace stereomap::cli {
namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT/SIGTERM; the run loop and its waits check it

#if STEREOMAP_HAVE_ROS
// `--bag-out`: each frame's planes, and at checkpoints the map and the path; a failed write
// stops the run (what map.cd and the maps hold stays).
class BagSink final : public pipeline::FrameSink {
 public:
  explicit BagSink(ros::BagOutput& bag) : bag_(bag) {}
  Status frame(const pipeline::MappedFrame& f) override {
    return bag_.add_frame(f.frame.time_s, f.result.robot, f.result.projected.segments);
  }
  Status checkpoint(const pipeline::RunProgress& p) override {
    return bag_.add_map(pipeline::map_of_run(p.pipeline, p.path));
  }

 private:
  ros::BagOutput& bag_;
};
#endif

// `--serve`: each frame, as map.cd holds it (records and #free line), to the live channel once
// map.cd has it (the run's own sinks come first), and a few thumbnails a second for the page.
class LiveSink final : public pipeline::FrameSink {
 public:
  LiveSink(std::shared_ptr<viewer::LiveChannel> live, int max_disparity)
      : live_(std::move(live)), max_disparity_(max_disparity) {}

  Status frame(const pipeline::MappedFrame& f) override {
    live_->push_frame(f.cd, f.free_cells);
    // Thumbnails a few times a second are all a page needs.
    if (f.frame.index % 3 == 0) {
      if (auto png = io::encode_thumbnail(as_view<std::uint8_t>(f.frame.left), {}); png) {
        live_->set_left_image_png(std::move(*png));
      }
      if (auto png = io::encode_disparity_thumbnail(f.result.disparity.view(), max_disparity_);
          png) {
        live_->set_disparity_png(std::move(*png));
      }
    }
    return Status::ok();
  }

 private:
  std::shared_ptr<viewer::LiveChannel> live_;
  int max_disparity_;
};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

struct RunArgs {
  std::vector<std::string> inputs;
  std::string outdir;
  std::string config;
  std::string preset;
  std::string calib;
  std::string poses;
  std::string matcher;
  std::optional<int> max_disparity;
  std::optional<double> mount_yaw_deg;
  std::vector<std::string> sets;  ///< --set KEY=VALUE
  long max_frames = -1;
  bool strict = false;
  bool realtime = false;
  std::string debug_dir;
  std::vector<long> debug_frames;
  int save_thumbnails = 0;  ///< --save-thumbnails[=N]: thumbnails_every_frames; 0 = not given
  bool serve = false;
  int port = 8080;
  std::string bind = "127.0.0.1";
  bool quiet = false;
  ros::BagTopicOptions bag;  ///< a bag's topics and frames (docs/ros.md)
  std::string bag_out;       ///< --bag-out FILE.bag
  BrokerArgs publish;  // --publish URL and its credentials
  std::string robot_id;
  std::string fleet_pose = "0,0,0";
  std::size_t publish_queue_frames = 3000;
  double publish_wait_s = 10;
};

// A ROS bag goes to stereomap/ros (where it is built), everything else to pipeline::open_input.
Expected<pipeline::OpenedInput> open_run_input(const RunArgs& a,
                                               const pipeline::PipelineConfig& config) {
  if (a.inputs.size() == 1 && ros::is_bag_path(a.inputs[0])) {
#if STEREOMAP_HAVE_ROS
    return ros::open_bag_input(a.inputs[0], a.bag, config);
#else
    return Status::error(a.inputs[0] + ": this stereomap was built without ROS (Debian's ROS "
                         "packages were not found when it was configured; docs/ros.md)");
#endif
  }
  pipeline::InputSpec spec;
  spec.paths = a.inputs;
  if (!a.calib.empty()) spec.calib = a.calib;
  if (!a.poses.empty()) spec.poses_csv = a.poses;
  return pipeline::open_input(spec, config);
}

// --matcher, --max-disparity and --mount-yaw-deg are --set of their keys, after the --set options.
Expected<pipeline::PipelineConfig> build_config(const RunArgs& a) {
  std::vector<pipeline::KeySetting> flags;
  const auto flag = [&](const char* option, const char* key, const std::string& value) {
    pipeline::KeySetting s{key, value};
    STEREOMAP_RETURN_IF_ERROR(pipeline::check_key_setting(s, std::string(option) + " " + value));
    flags.push_back(std::move(s));
    return Status::ok();
  };
  if (!a.matcher.empty()) STEREOMAP_RETURN_IF_ERROR(flag("--matcher", "matcher.kind", a.matcher));
  if (a.max_disparity) {
    STEREOMAP_RETURN_IF_ERROR(flag("--max-disparity", "matcher.max_disparity",
                                   std::to_string(*a.max_disparity)));
  }
  if (a.mount_yaw_deg) {
    STEREOMAP_RETURN_IF_ERROR(
        flag("--mount-yaw-deg", "mount.yaw_deg", exact_number_text(*a.mount_yaw_deg)));
  }
  auto config = configure(a.config, a.preset, a.sets, flags);
  if (!config) return config.status();
  if (a.save_thumbnails != 0) {
    if (a.save_thumbnails < 1 || a.save_thumbnails > 100000) {
      return Status::error("--save-thumbnails=N: N must be in [1, 100000] (without =N: every frame)");
    }
    config->thumbnails_every_frames = a.save_thumbnails;
  }
  return config;
}

#ifdef STEREOMAP_HAVE_MQTT
// --publish: each frame written to map.cd also goes to the broker, numbered by its index in
// map.cd, and summary.json gets the publisher's counts (after waiting, bounded, for its acks).
class PublishSink final : public pipeline::FrameSink {
 public:
  PublishSink(std::shared_ptr<fleet::FramePublisher> publisher, double resolution_mm,
              std::string url, std::chrono::milliseconds wait, std::size_t queue_frames)
      : publisher_(std::move(publisher)), resolution_mm_(resolution_mm), url_(std::move(url)),
        wait_(wait), queue_frames_(queue_frames) {}

  Status frame(const pipeline::MappedFrame& f) override {
    fleet::FrameMessage m;
    m.seq = f.number;
    m.resolution_mm = resolution_mm_;
    m.sent_us = fleet::now_us();
    m.frame = f.cd;
    publisher_->publish(m.seq, fleet::encode_frame(m));
    return Status::ok();
  }
  void summarize(nlohmann::json& j) override {
    const fleet::PublisherStats s = publisher_->finish(wait_);
    j["publish"] = {{"broker", url_},
                    {"queue_frames", queue_frames_},
                    {"frames", s.published},
                    {"acknowledged", s.acknowledged},
                    {"waited_offline", s.waited_offline},
                    {"dropped_queue_full", s.dropped},
                    {"unsent", s.dropped + s.pending},
                    {"connects", s.connects}};
  }

 private:
  std::shared_ptr<fleet::FramePublisher> publisher_;
  double resolution_mm_;
  std::string url_;
  std::chrono::milliseconds wait_;
  std::size_t queue_frames_;
};
#endif

// --publish: connects the publisher and returns its sink.
Expected<std::unique_ptr<pipeline::FrameSink>> start_publishing(const RunArgs& a,
                                                                const pipeline::Pipeline& pipe,
                                                                const Mount& mount) {
#ifdef STEREOMAP_HAVE_MQTT
  if (a.robot_id.empty()) return Status::error("--publish needs --robot-id");
  auto client = client_options(a.publish, "--publish");
  if (!client) return client.status();
  fleet::RobotInfo info;
  info.robot_id = a.robot_id;
  info.resolution_mm = pipe.config().grid.resolution_mm;
  auto pose = fleet::parse_fleet_pose(a.fleet_pose);
  if (!pose) return pose.status().with_context("--fleet-pose");
  info.fleet_pose = *pose;
  info.settings = pipeline::to_json(pipe.config(), mount);
  fleet::PublisherOptions po;
  po.client = *client;
  po.queue_frames = a.publish_queue_frames;
  auto started = fleet::FramePublisher::start(po, info);
  if (!started) return started.status();
  return std::unique_ptr<pipeline::FrameSink>(std::make_unique<PublishSink>(
      std::move(*started), info.resolution_mm, a.publish.url,
      std::chrono::milliseconds(static_cast<long>(a.publish_wait_s * 1000)), po.queue_frames));
#else
  (void)pipe, (void)mount;
  return no_mqtt_support("--publish " + a.publish.url);
#endif
}

Status run_command(const RunArgs& a) {
  auto config = build_config(a);
  if (!config) return config.status();
#if !STEREOMAP_HAVE_ROS
  if (!a.bag_out.empty()) {
    return Status::error("--bag-out " + a.bag_out + ": this stereomap was built without ROS "
                         "(Debian's ROS packages were not found when it was configured; docs/ros.md)");
  }
#endif
  if (!a.bag_out.empty() && !ros::is_bag_path(a.bag_out)) {
    return Status::error("--bag-out " + a.bag_out + ": must name a .bag file");
  }
  auto input = open_run_input(a, *config);
  if (!input) return input.status();
  for (const auto& note : input->notes) std::cerr << "stereomap run: note: " << note << "\n";
  auto pipe = pipeline::Pipeline::create(*config, input->rig, input->mount);
  if (!pipe) return pipe.status();

  pipeline::RunOptions options;
  options.outdir = a.outdir;
  options.bad_frames = a.strict ? pipeline::BadFramePolicy::kStop : pipeline::BadFramePolicy::kSkip;
  options.realtime = a.realtime;
  options.max_frames = a.max_frames;
  options.ground_truth = input->ground_truth;
  options.sonar_ring = input->sonar_ring;
  options.input_name = input->name;
  options.stop = &g_stop;
  options.progress = !a.quiet;
  if (!a.debug_dir.empty()) {
    options.debug_dir = a.debug_dir;
    if (!a.debug_frames.empty()) options.debug_frames = {a.debug_frames.begin(), a.debug_frames.end()};
  }
  options.on_warning = [](const std::string& msg) {
    // Under the stderr lock: the read-ahead thread may be decoding with fd 2 captured.
    print_stderr_line("stereomap run: skipped " + msg);
  };

  // Live viewer: a channel the loop pushes each written frame to, and a server on OUTDIR.
  std::shared_ptr<viewer::LiveChannel> live;
  std::optional<LiveSink> live_sink;
  std::unique_ptr<viewer::Server> server;
  if (a.serve) {
    std::error_code ec;
    std::filesystem::create_directories(a.outdir, ec);
    viewer::LiveChannelOptions lo;
    lo.resolution_mm = static_cast<int>(config->grid.resolution_mm);
    auto ch = viewer::LiveChannel::create(lo);
    if (!ch) return ch.status();
    live = *ch;
    live->set_camera_fov(pipeline::field_of_view(pipe->config(), pipe->rig(), pipe->mount()));
    viewer::ServerOptions so;
    so.outdir = a.outdir;
    so.port = a.port;
    so.bind_address = a.bind;
    if (!viewer::is_loopback_address(a.bind)) {
      std::cerr << "stereomap run: warning: --bind " << a.bind
                << " serves the map to other machines on the network\n";
    }
    auto s = viewer::Server::start(so, live);
    if (!s) return s.status();
    server = std::move(*s);
    std::cerr << "stereomap run: live map at " << server->url() << "\n";
    live_sink.emplace(live, pipe->config().matcher.max_disparity);
    options.sinks.push_back(&*live_sink);
  }

#if STEREOMAP_HAVE_ROS
  // --bag-out: the planes of every frame, the map and the path at checkpoints and at the end.
  std::optional<ros::BagOutput> bag_out;
  std::optional<BagSink> bag_sink;
  if (!a.bag_out.empty()) {
    auto b = ros::BagOutput::create(a.bag_out);
    if (!b) return b.status();
    bag_out.emplace(std::move(*b));
    bag_sink.emplace(*bag_out);
    options.sinks.push_back(&*bag_sink);
  }
#endif
  std::unique_ptr<pipeline::FrameSink> publish_sink;
  if (!a.publish.url.empty()) {
    auto started = start_publishing(a, *pipe, input->mount);
    if (!started) return started.status();
    publish_sink = std::move(*started);
    options.sinks.push_back(publish_sink.get());
  } else if (!a.robot_id.empty()) {
    return Status::error("--robot-id: only with --publish");
  }

  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  auto summary = pipeline::run(*pipe, *input->source, options);
  // A read still blocked after a stop or a failure (a hung mount, a camera) runs on in the
  // reader thread, inside the source: keep the source alive until the process exits.
  if (!summary || summary->reader_left_running) {
    static std::unique_ptr<io::FrameSource> kept;
    kept = std::move(input->source);
  }
  if (live) {
    live->close();
    // Pages get "run finished" before the server goes (at most a second).
    live->wait_for_streams(std::chrono::seconds(1));
  }
  if (server) server->stop();
  if (!summary) return summary.status();
#if STEREOMAP_HAVE_ROS
  if (bag_out) STEREOMAP_RETURN_IF_ERROR(bag_out->close());
#endif
  if (!a.quiet) {
    print_summary(*summary, a.outdir);
    if (summary->json.contains("publish")) {
      const auto& p = summary->json["publish"];
      std::printf("published %ld frames to %s: %ld acknowledged, %ld unsent\n",
                  p["frames"].get<long>(), a.publish.url.c_str(), p["acknowledged"].get<long>(),
                  p["unsent"].get<long>());
    }
  }
  if (summary->interrupted) exit_code_for_success() = kExitInterrupted;
  return Status::ok();
}

const CommandSpec kRun{
    "run", "Map a data set, KITTI sequence, ROS bag, stereo pair or video into OUTDIR",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<RunArgs>();
      sub.add_option("input", a->inputs,
                     "Data set folder, KITTI folder, ROS bag (.bag), video file, camera:N, or "
                     "LEFT RIGHT images")
          ->type_name("PATH")
          ->required()
          ->expected(1, 2);
      sub.add_option("-o,--output", a->outdir, "Output folder (made if missing)")->type_name("DIR")->required();
      sub.add_option("--config", a->config, "YAML config (docs/configuration.md)")->type_name("FILE");
      add_set_option(sub, a->sets);
      sub.add_option("--preset", a->preset,
                     "default | thesis-corridor | thesis-lowlight | thesis-open-area")
          ->type_name("NAME")
          ->check(CLI::IsMember(pipeline::preset_names()));
      sub.add_option("--calib", a->calib,
                     "calibration for a stereo pair or a video: calib.yaml, ROS camera_info "
                     "left.yaml (right.yaml beside it) or OpenCV stereo YAML/XML")->type_name("FILE");
      sub.add_option("--poses", a->poses, "Odometry CSV (poses.csv layout) for a video")->type_name("FILE");
      sub.add_option("--matcher", a->matcher, "sgm | bt | opencv-bm | opencv-sgbm | ground-truth (a simulated data set's gt/disparity; overrides the config)")->type_name("NAME")
          ->check(CLI::IsMember(stereo::matcher_kind_names()));
      sub.add_option("--max-disparity", a->max_disparity,
                     "D, the largest disparity searched (" + key_help("matcher.max_disparity") +
                         "; overrides the config)")
          ->type_name("N");
      sub.add_option("--mount-yaw-deg", a->mount_yaw_deg,
                     "Camera yaw on the robot: 0 forward, 90 left, 270 right (" +
                         key_help("mount.yaw_deg") + "; overrides the input)")
          ->type_name("DEG");
      sub.add_option("--max-frames", a->max_frames, "Stop after N frames");
      sub.add_flag("--strict", a->strict, "Stop at the first bad frame instead of skipping it");
      sub.add_flag("--realtime", a->realtime, "Pace frames at the input's rate");
      sub.add_option("--debug-dir", a->debug_dir, "Write the stage pictures of --debug-frames here")->type_name("DIR");
      sub.add_option("--debug-frames", a->debug_frames, "Frame indexes for --debug-dir (default 0)")
          ->delimiter(',');
      // A flag with an optional value: `--save-thumbnails` is every frame (1), `--save-thumbnails=5`
      // every fifth; it never takes the next argument (an input path) as its value. The range is
      // checked in build_config: CLI11 reads "=0" as a negated flag (-1) before any check.
      sub.add_flag("--save-thumbnails", a->save_thumbnails,
                   "Save each frame's left image and disparity (with =N, every Nth frame's) as "
                   "thumbnails in OUTDIR/thumbs for the viewer (config: thumbnails_every_frames)")
          ->type_name("[=N]")
          ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
      CLI::Option* serve = sub.add_flag("--serve", a->serve, "Serve the live map viewer while mapping");
      // Without --serve nothing listens: a port or an address given alone is a mistake to say.
      sub.add_option("--port", a->port, "Port for --serve (default 8080; 0 = any free)")
          ->check(CLI::Range(0, 65535))
          ->needs(serve);
      sub.add_option("--bind", a->bind, "Address for --serve (default 127.0.0.1)")
          ->type_name("ADDRESS")
          ->needs(serve);
      sub.add_flag("-q,--quiet", a->quiet, "No progress line and no summary");
      sub.add_option("--bag-out", a->bag_out,
                     "Also write the run as a ROS bag: /map, /path, /planes (docs/ros.md)")
          ->type_name("FILE");
      sub.add_option("--left-topic", a->bag.left_image, "Bag: left images (Image or CompressedImage)")
          ->type_name("TOPIC")
          ->capture_default_str();
      sub.add_option("--right-topic", a->bag.right_image, "Bag: right images")
          ->type_name("TOPIC")
          ->capture_default_str();
      sub.add_option("--left-info-topic", a->bag.left_info, "Bag: left CameraInfo")
          ->type_name("TOPIC")
          ->capture_default_str();
      sub.add_option("--right-info-topic", a->bag.right_info, "Bag: right CameraInfo")
          ->type_name("TOPIC")
          ->capture_default_str();
      sub.add_option("--odom-topic", a->bag.odom,
                     "Bag: nav_msgs/Odometry (without it: tf --odom-frame -> --base-frame)")
          ->type_name("TOPIC")
          ->capture_default_str();
      sub.add_option("--odom-frame", a->bag.odom_frame, "Bag: the odometry frame")
          ->type_name("FRAME")
          ->capture_default_str();
      sub.add_option("--base-frame", a->bag.base_frame,
                     "Bag: the robot's frame on the floor; /tf_static gives it -> the camera")
          ->type_name("FRAME")
          ->capture_default_str();
      sub.add_option("--publish", a->publish.url,
                     "Send every frame to an MQTT broker, mqtt://HOST:PORT (docs/fleet.md)")
          ->type_name("URL");
      sub.add_option("--robot-id", a->robot_id, "This robot's id in the fleet: [A-Za-z0-9_-]{1,64}")
          ->type_name("ID");
      sub.add_option("--fleet-pose", a->fleet_pose,
                     "Where this run's world frame sits in the fleet frame: X_MM,Y_MM,THETA_DEG "
                     "(default 0,0,0)")
          ->type_name("X_MM,Y_MM,THETA_DEG");
      sub.add_option("--publish-queue", a->publish_queue_frames,
                     "Frames kept for the broker until acknowledged (default 3000); more are dropped "
                     "and counted")
          ->check(CLI::Range(1, 1000000));
      sub.add_option("--publish-wait-s", a->publish_wait_s,
                     "At the end, wait up to this long for the broker's last acknowledgements "
                     "(default 10)")
          ->check(CLI::Range(0.0, 3600.0));
      add_broker_credentials(sub, a->publish);
      return [a] { return run_command(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(kRun);

}  // namespace
}  // namespace stereomap::cli
