#include "stereomap/ros/live_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>


#include "stereomap/core/files.h"
#include "stereomap/io/map_export.h"
#include "stereomap/ros/bag_input.h"
#include "stereomap/ros/bag_output.h"
#include "stereomap/ros/stereo_frames.h"

namespace stereomap::ros {

namespace {

using Clock = std::chrono::steady_clock;
using FrameItem = Expected<std::optional<io::StereoFrame>>;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// What the callbacks (the connection's spinner thread) hand to the mapping (the runner's
// threads): the CameraInfo pair and the mount until the pipeline is made, then frames. Image
// pairs wait here for the odometry that covers their stamp, as a bag's frames are posed by the
// odometry around them; made frames wait in a queue of `queue_frames`, whose oldest is dropped
// (and counted) when mapping falls behind the camera.
class LiveInput {
 public:
  explicit LiveInput(const LiveNodeOptions& o) : o_(o), log_due_(Clock::now()) {}

  // -- the spinner thread
  void on_pair(ImageMsg&& left, ImageMsg&& right) {
    std::lock_guard making(making_);
    std::vector<std::pair<ImageMsg, ImageMsg>> ready;
    {
      std::lock_guard lock(mutex_);
      if (!first_pair_) first_pair_ = Clock::now();
      pending_.emplace_back(std::move(left), std::move(right));
      if (width_ == 0) {
        // Before the pipeline is made (the CameraInfo, the mount): the pairs wait, the first
        // of a bag among them, up to a bound.
        ++pairs_before_rig_;
        while (pending_.size() > kMaxWaiting) {
          pending_.pop_front();
          ++dropped_before_rig_;
        }
        return;
      }
      ready = take_posed();
    }
    make_frames(std::move(ready));
  }

  void on_odometry(const PlanarPoseMsg& pose) {
    std::lock_guard making(making_);
    std::vector<std::pair<ImageMsg, ImageMsg>> ready;
    {
      std::lock_guard lock(mutex_);
      if (!odometry_.empty() && pose.stamp_ns < odometry_.last().stamp_ns) {
        ++odometry_back_;
        if (odometry_back_ == 1 || seconds_since(odometry_logged_) >= o_.log_every_s) {
          odometry_logged_ = Clock::now();
          log(o_.ros.topics.odom + ": a message stamped " + seconds_text(pose.stamp_ns) +
              " came after one stamped " + seconds_text(odometry_.last().stamp_ns) +
              ": odometry must not go back in time; ignored (" + std::to_string(odometry_back_) +
              " so far)");
        }
        return;
      }
      odometry_.add(pose);
      if (width_ == 0) return;
      ready = take_posed();
    }
    make_frames(std::move(ready));
  }

  void on_camera_info(bool right, CameraInfoMsg&& info) {
    std::lock_guard lock(mutex_);
    if (!info_[right ? 1 : 0]) info_[right ? 1 : 0] = std::move(info);  // the first, as a bag's
  }

  void on_tf_static(std::vector<TransformMsg>&& transforms) {
    std::lock_guard lock(mutex_);
    for (auto& t : transforms) tf_static_.push_back(std::move(t));
  }

  // -- set-up, on the main thread
  struct Camera {
    std::optional<CameraInfoMsg> left, right;
    long pairs_before = 0;
    std::optional<Clock::time_point> first_pair;
  };
  Camera camera() {
    std::lock_guard lock(mutex_);
    return {info_[0], info_[1], pairs_before_rig_, first_pair_};
  }
  std::vector<TransformMsg> tf_static() {
    std::lock_guard lock(mutex_);
    return tf_static_;
  }
  /// From now on, pairs (those waiting first) become frames of this size.
  void start_frames(int width, int height) {
    std::lock_guard making(making_);
    std::vector<std::pair<ImageMsg, ImageMsg>> ready;
    {
      std::lock_guard lock(mutex_);
      width_ = width;
      height_ = height;
      ready = take_posed();
    }
    make_frames(std::move(ready));
  }

  // -- the runner's reader thread
  FrameItem next() {
    std::unique_lock lock(mutex_);
    for (;;) {
      if (!frames_.empty()) break;
      if (o_.stop && o_.stop->load()) return std::optional<io::StereoFrame>{};
      // The flag is set by a signal handler, which cannot notify: poll it.
      changed_.wait_for(lock, std::chrono::milliseconds(20));
    }
    FrameItem item = std::move(frames_.front());
    frames_.pop_front();
    if (!first_taken_) first_taken_ = Clock::now();
    return item;
  }

  struct Counts {
    long dropped = 0;
    long dropped_before_rig = 0;
    long odometry_back = 0;
    std::optional<Clock::time_point> first_taken;
  };
  Counts counts() {
    std::lock_guard lock(mutex_);
    return {dropped_, dropped_before_rig_, odometry_back_, first_taken_};
  }
  /// At the end: the drops no line has told yet.
  void log_untold_drops() {
    std::lock_guard lock(mutex_);
    if (dropped_since_log_ > 0) log_drops();
  }
  /// The stamp of a frame of this input, from its time_s.
  std::uint64_t stamp_of(double time_s) {
    std::lock_guard lock(mutex_);
    return first_stamp_.value_or(0) + static_cast<std::uint64_t>(std::llround(std::max(0.0, time_s) * 1e9));
  }

 private:
  // A pair waits for a pose after its stamp (or at it); a pair before the odometry's start, or
  // waiting behind too many others, is made now and turns out a bad frame.
  std::vector<std::pair<ImageMsg, ImageMsg>> take_posed() {
    std::vector<std::pair<ImageMsg, ImageMsg>> ready;
    while (!pending_.empty()) {
      const std::uint64_t stamp = pending_.front().first.stamp_ns;
      const bool covered = !odometry_.empty() && odometry_.last().stamp_ns >= stamp;
      if (!covered && pending_.size() <= kMaxWaiting) break;
      ready.push_back(std::move(pending_.front()));
      pending_.pop_front();
    }
    return ready;
  }

  // Outside the lock: the pixels are converted here, while the mapping goes on.
  void make_frames(std::vector<std::pair<ImageMsg, ImageMsg>> pairs) {
    for (auto& [left, right] : pairs) {
      FrameItem item = make_frame(left, right);
      std::lock_guard lock(mutex_);
      if (frames_.size() >= o_.queue_frames) {
        frames_.pop_front();
        ++dropped_;
        ++dropped_since_log_;
      }
      frames_.push_back(std::move(item));
      // Throttled: the first drop at once, then at most one line every log_every_s.
      if (dropped_since_log_ > 0 && (dropped_ == dropped_since_log_ ||
                                     seconds_since(log_due_) >= o_.log_every_s)) {
        log_drops();
      }
      changed_.notify_all();
    }
  }

  void log_drops() {
    log("dropped " + std::to_string(dropped_since_log_) + " frames in the last " +
        number(seconds_since(log_due_)) + " s: mapping is slower than the camera (a queue of " +
        std::to_string(o_.queue_frames) + " frames, --queue-frames); " +
        std::to_string(dropped_) + " dropped in all");
    dropped_since_log_ = 0;
    log_due_ = Clock::now();
  }

  FrameItem make_frame(const ImageMsg& left, const ImageMsg& right) {
    io::StereoFrame f;
    std::optional<Pose2D> pose;
    std::string span;
    {
      std::lock_guard lock(mutex_);
      f.index = index_++;
      if (!first_stamp_) first_stamp_ = left.stamp_ns;
      f.time_s = static_cast<double>(static_cast<long long>(left.stamp_ns - *first_stamp_)) * 1e-9;
      pose = odometry_.at(left.stamp_ns);
      span = odometry_.span();
      if (pose) odometry_.forget_before(left.stamp_ns);
    }
    const BagTopicOptions& t = o_.ros.topics;
    f.name = t.left_image + " at " + seconds_text(left.stamp_ns);
    auto l = gray_of_image(left, width_, height_, t.left_image + " at " + seconds_text(left.stamp_ns));
    if (!l) return l.status();
    auto r = gray_of_image(right, width_, height_, t.right_image + " at " + seconds_text(right.stamp_ns));
    if (!r) return r.status();
    f.left = *l;
    f.right = *r;
    if (!pose) {
      return Status::error(t.odom + ": no odometry at " + seconds_text(left.stamp_ns) +
                           " (it covers " + span + ")");
    }
    f.odometry = pose;
    return std::optional<io::StereoFrame>(std::move(f));
  }

  void log(const std::string& line) const {
    if (o_.log) o_.log(line);
  }

  static constexpr std::size_t kMaxWaiting = 64;

  const LiveNodeOptions& o_;
  // Held while pairs become frames (on the spinner thread, and once on the main thread), so
  // that frames are made and queued in their order; mutex_ guards the state within.
  std::mutex making_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::optional<CameraInfoMsg> info_[2];
  std::vector<TransformMsg> tf_static_;
  PoseTrack odometry_;
  std::deque<std::pair<ImageMsg, ImageMsg>> pending_;
  std::deque<FrameItem> frames_;
  int width_ = 0, height_ = 0;
  long index_ = 0;
  std::optional<std::uint64_t> first_stamp_;
  std::optional<Clock::time_point> first_pair_, first_taken_;
  long pairs_before_rig_ = 0, dropped_before_rig_ = 0, dropped_ = 0, dropped_since_log_ = 0, odometry_back_ = 0;
  Clock::time_point log_due_, odometry_logged_;
};

class LiveSource final : public io::FrameSource {
 public:
  explicit LiveSource(LiveInput& input) : input_(input) {}
  FrameItem next() override { return input_.next(); }
  [[nodiscard]] long size() const override { return -1; }

 private:
  LiveInput& input_;
};

// What the node publishes, from the runner's thread (a sink's frame() and checkpoint(), and
// RunOptions::on_idle), where the grids do not change under it; and summary.json's `ros`.
class Publisher final : public pipeline::FrameSink {
 public:
  Publisher(RosConnection& ros, const pipeline::Pipeline& pipe, LiveInput& input, double rate_hz)
      : ros_(ros), pipe_(pipe), input_(input),
        period_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz))) {}

  Status frame(const pipeline::MappedFrame& f) override {
    add_frame(f.frame, f.result);
    return Status::ok();
  }
  Status checkpoint(const pipeline::RunProgress&) override {
    publish_map();
    return Status::ok();
  }
  void summarize(nlohmann::json& j) override {
    const LiveInput::Counts c = input_.counts();
    j["ros"] = {{"master", ros_.master_uri()},
                {"dropped_frames", c.dropped},
                {"dropped_before_camera_info", c.dropped_before_rig},
                {"odometry_back_in_time", c.odometry_back},
                {"maps_published", maps()},
                {"map_updates_published", updates()},
                {"mapping_fps", fps(c.first_taken, j["frames"].get<long>())}};
  }

  void add_frame(const io::StereoFrame& frame, const pipeline::FrameResult& r) {
    const std::uint64_t stamp = input_.stamp_of(frame.time_s);
    last_stamp_ = stamp;
    path_.push_back({r.robot.x_mm, r.robot.y_mm});
    path_msg_.poses.push_back({stamp, r.robot.x_mm / 1000.0, r.robot.y_mm / 1000.0, r.robot.theta_rad});
    SegmentsMarkerMsg m;
    m.stamp_ns = stamp;
    for (const mapping::WorldSegment& s : r.projected.segments) {
      m.segments.push_back({s.a_mm.x / 1000.0, s.a_mm.y / 1000.0, s.b_mm.x / 1000.0, s.b_mm.y / 1000.0});
    }
    ros_.publish(m);
    publish_update(r.cells, stamp);
    ++unpublished_;
    last_done_ = Clock::now();
    publish_if_due();
  }

  void publish_if_due() {
    if (unpublished_ > 0 && Clock::now() >= due_) publish_map();
  }

  /// The map as map.pgm has it now, and the path; nothing before the first frame.
  void publish_map() {
    const io::RosMap map = pipeline::map_of_run(pipe_, path_);
    if (map.cells.width() == 0) return;
    const OccupancyGridMsg grid = occupancy_grid_of(map, last_stamp_, "map");
    ros_.publish(grid);
    path_msg_.stamp_ns = last_stamp_;
    ros_.publish(path_msg_);
    const double res_mm = pipe_.config().grid.resolution_mm;
    const int x0 = static_cast<int>(std::lround(map.origin_x_m * 1000.0 / res_mm));
    const int y0 = static_cast<int>(std::lround(map.origin_y_m * 1000.0 / res_mm));
    map_box_ = {x0, y0, x0 + grid.width - 1, y0 + grid.height - 1};
    unpublished_ = 0;
    ++maps_;
    due_ = Clock::now() + period_;
  }

  [[nodiscard]] long maps() const { return maps_; }
  [[nodiscard]] long updates() const { return updates_; }
  [[nodiscard]] double fps(std::optional<Clock::time_point> first_taken, long frames) const {
    if (!first_taken || !last_done_ || frames == 0) return 0.0;
    const double s = std::chrono::duration<double>(*last_done_ - *first_taken).count();
    return s > 0 ? static_cast<double>(frames) / s : 0.0;
  }

 private:
  // The cells the frame changed that the last /map holds, as map.pgm has them now.
  void publish_update(const mapping::FrameCells& cells, std::uint64_t stamp) {
    if (map_box_.empty()) return;
    mapping::CellBox changed;
    for (const auto& c : cells.hits) changed.extend(c);
    if (pipe_.config().overlay) {
      for (const auto& c : cells.misses) changed.extend(c);
    }
    const mapping::CellBox box{std::max(changed.min_x, map_box_.min_x),
                               std::max(changed.min_y, map_box_.min_y),
                               std::min(changed.max_x, map_box_.max_x),
                               std::min(changed.max_y, map_box_.max_y)};
    if (changed.empty() || box.empty()) return;
    const io::RosMap part = pipe_.config().overlay ? io::occupancy_to_ros_map(pipe_.occupancy(), box)
                                                   : io::detections_to_ros_map(pipe_.detections(), box);
    const OccupancyGridMsg cells_msg = occupancy_grid_of(part, stamp, "map");
    OccupancyGridUpdateMsg u;
    u.stamp_ns = stamp;
    u.x = box.min_x - map_box_.min_x;
    u.y = box.min_y - map_box_.min_y;
    u.width = cells_msg.width;
    u.height = cells_msg.height;
    u.data = cells_msg.data;
    ros_.publish(u);
    ++updates_;
  }

  RosConnection& ros_;
  const pipeline::Pipeline& pipe_;
  LiveInput& input_;
  Clock::duration period_;
  Clock::time_point due_{};
  std::vector<Point2> path_;
  PathMsg path_msg_;
  std::uint64_t last_stamp_ = 0;
  mapping::CellBox map_box_;
  long unpublished_ = 0, maps_ = 0, updates_ = 0;
  std::optional<Clock::time_point> last_done_;
};

// The config file (or the preset), then the node's private ROS parameters with the same keys.
Expected<pipeline::PipelineConfig> node_config(const LiveNodeOptions& o, const RosConnection& ros) {
  auto params = ros.private_parameters_yaml();
  if (!params) return params.status();
  const std::string params_name = "ROS parameters (~ = /" + o.ros.node_name + "/)";
  // Alone first, so that a wrong key or value is named as a parameter's.
  auto alone = pipeline::parse_config(*params, params_name);
  if (!alone) return alone.status();
  std::string file_text;
  if (!o.config.empty()) {
    auto c = pipeline::load_config(o.config);  // its own messages name the file
    if (!c) return c.status();
    auto text = read_file(o.config);
    if (!text) return text.status();
    file_text = *text;
  } else {
    file_text = "preset: " + (o.preset.empty() ? std::string("default") : o.preset) + "\n";
  }
  auto merged = pipeline::merge_config_text(file_text, *params, params_name);
  if (!merged) return merged.status();
  return pipeline::parse_config(*merged, (o.config.empty() ? "--preset" : o.config.string()) +
                                             " with the " + params_name);
}

// Waits `seconds` (or until `done`), polling the stop flag; false when stopped.
template <typename Done>
bool wait_for(const LiveNodeOptions& o, double seconds, Done&& done) {
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(seconds));
  while (!done()) {
    if (o.stop && o.stop->load()) return false;
    if (Clock::now() >= until) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace

Status validate(const LiveNodeOptions& o) {
  // "--flag = value: must be in range".
  auto outside = [](const std::string& flag, const std::string& value, const char* range) {
    return Status::error(flag + " = " + value + ": must be in " + range);
  };
  if (!(o.map_rate_hz > 0 && o.map_rate_hz <= 100)) {
    return outside("--map-rate-hz", number(o.map_rate_hz), "(0, 100]");
  }
  if (o.queue_frames < 1 || o.queue_frames > 100000) {
    return outside("--queue-frames", std::to_string(o.queue_frames), "[1, 100000]");
  }
  if (!(o.camera_info_wait_s > 0 && o.camera_info_wait_s <= 3600)) {
    return outside("--camera-info-wait-s", number(o.camera_info_wait_s), "(0, 3600]");
  }
  if (!(o.tf_static_wait_s >= 0 && o.tf_static_wait_s <= 3600)) {
    return outside("--tf-static-wait-s", number(o.tf_static_wait_s), "[0, 3600]");
  }
  if (o.ros.sync_queue < 1 || o.ros.sync_queue > 1000) {
    return outside("--sync-queue", std::to_string(o.ros.sync_queue), "[1, 1000]");
  }
  if (!(o.ros.max_pair_interval_s > 0 && o.ros.max_pair_interval_s <= 1)) {
    return Status::error("--max-pair-interval-s: must be in (0, 1]");
  }
  return Status::ok();
}

Expected<pipeline::RunSummary> run_live_node(const LiveNodeOptions& o) {
  STEREOMAP_RETURN_IF_ERROR(validate(o));
  // Made before the connection, so that they outlive its spinner thread, which calls them.
  LiveInput input(o);
  RosCallbacks callbacks;
  callbacks.on_pair = [&](ImageMsg&& l, ImageMsg&& r) { input.on_pair(std::move(l), std::move(r)); };
  callbacks.on_camera_info = [&](bool right, CameraInfoMsg&& c) { input.on_camera_info(right, std::move(c)); };
  callbacks.on_odometry = [&](const PlanarPoseMsg& p) { input.on_odometry(p); };
  callbacks.on_tf_static = [&](std::vector<TransformMsg>&& t) { input.on_tf_static(std::move(t)); };

  auto ros = RosConnection::start(o.ros);
  if (!ros) return ros.status();
  auto config = node_config(o, **ros);
  if (!config) return config.status();
  if (config->matcher.kind == stereo::MatcherKind::kGroundTruth) {
    return Status::error("--matcher ground-truth: live images have no true disparity");
  }
  STEREOMAP_RETURN_IF_ERROR((*ros)->subscribe(callbacks));
  const BagTopicOptions& t = o.ros.topics;
  if (o.log) {
    o.log("waiting for " + t.left_info + " and " + t.right_info + " (master " +
          (*ros)->master_uri() + ")");
  }

  // The CameraInfo pair: its absence is told once images have come without it for a while.
  LiveInput::Camera cam;
  for (;;) {
    if (o.stop && o.stop->load()) return pipeline::RunSummary{};
    cam = input.camera();
    if (cam.left && cam.right) break;
    if (cam.first_pair && seconds_since(*cam.first_pair) > o.camera_info_wait_s) {
      const std::string& missing = !cam.left ? t.left_info : t.right_info;
      return Status::error(missing + ": no sensor_msgs/CameraInfo in " + number(o.camera_info_wait_s) +
                           " s while " + std::to_string(cam.pairs_before) + " image pairs came on " +
                           t.left_image + " and " + t.right_image +
                           ": the rig (fx, cx, cy, baseline) comes from it; see --left-info-topic, "
                           "--right-info-topic");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  auto rig = rig_from_camera_info(*cam.left, *cam.right, t.left_info + " and " + t.right_info);
  if (!rig) return rig.status();

  // The mount: base_frame → the left camera's optical frame on /tf_static, which is latched.
  std::optional<Mount> mount;
  std::string mount_error;
  auto find_mount = [&] {
    auto c = transform_chain(input.tf_static(), t.base_frame, cam.left->frame_id);
    if (!c) return false;
    auto m = mount_from_transform(*c, t.tf_static);
    if (!m) {
      mount_error = m.status().message();
    } else {
      mount = *m;
    }
    return true;
  };
  if (!wait_for(o, o.tf_static_wait_s, find_mount)) return pipeline::RunSummary{};
  if (!mount_error.empty()) return Status::error(mount_error);
  if (!mount && o.log) {
    o.log("note: no " + t.base_frame + " → '" + cam.left->frame_id +
          "' (the left CameraInfo's frame) on " + t.tf_static + " within " +
          number(o.tf_static_wait_s) + " s: the camera's mount comes from the config's mount: "
          "section only");
  }
  auto pipe = pipeline::Pipeline::create(*config, *rig, pipeline::effective_mount(*config, mount.value_or(Mount{})));
  if (!pipe) return pipe.status();
  input.start_frames(rig->intrinsics.width, rig->intrinsics.height);
  if (o.log) {
    o.log("mapping " + t.left_image + " and " + t.right_image + " (" +
          std::to_string(rig->intrinsics.width) + "x" + std::to_string(rig->intrinsics.height) +
          ") into " + o.outdir.string());
  }

  Publisher publisher(**ros, *pipe, input, o.map_rate_hz);
  pipeline::RunOptions run;
  run.outdir = o.outdir;
  run.bad_frames = o.strict ? pipeline::BadFramePolicy::kStop : pipeline::BadFramePolicy::kSkip;
  run.input_name = "ros:" + (*ros)->master_uri();
  run.stop = o.stop;
  run.progress = false;
  run.sinks.push_back(&publisher);
  run.on_idle = [&] { publisher.publish_if_due(); };
  run.on_warning = [&](const std::string& msg) {
    if (o.log) o.log("skipped " + msg);
  };
  LiveSource source(input);
  auto summary = pipeline::run(*pipe, source, run);
  input.log_untold_drops();
  // roscpp sends on its own thread and has no flush: give the last /map and /path (published
  // by the final checkpoint) a moment to reach the subscribers before the node leaves.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  return summary;
}

}  // namespace stereomap::ros
