// The C++17 side of the ROS boundary (see bag_file.h): rosbag_storage and the generated
// messages, turned into plain structs and back. Every rosbag or deserialisation exception is
// caught here and becomes a Status naming the bag.

#include "stereomap/ros/bag_file.h"

#include <cmath>
#include <cstdio>
#include <map>

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "stereomap/ros/messages.h"

namespace stereomap::ros {

namespace {

constexpr const char* kCameraInfoType = "sensor_msgs/CameraInfo";
constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";
constexpr const char* kOdometryType = "nav_msgs/Odometry";
constexpr const char* kTfType = "tf2_msgs/TFMessage";

using messages::from_ros;
using messages::header_of;
using messages::to_ros;
using messages::to_time;

Status error_of(const std::string& path, const std::exception& e) {
  return Status::error(path + ": " + e.what());
}

// Runs `body` (which returns a Status or an Expected) with rosbag's and roscpp's exceptions
// turned into an error naming the bag.
template <typename F>
auto guarded(const std::string& path, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const std::exception& e) {
    return error_of(path, e);
  }
}

// Every message of one topic checked for its type; `each` gets the instantiated message.
template <typename Msg, typename F>
Status for_each_message(const rosbag::Bag& bag, const std::string& path, const std::string& topic,
                        const char* type, F&& each) {
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    if (m.getDataType() != type) {
      return Status::error(path + ": " + topic + " carries " + m.getDataType() + ", not " + type);
    }
    boost::shared_ptr<Msg> msg = m.instantiate<Msg>();
    if (!msg) return Status::error(path + ": " + topic + ": cannot read a " + type + " message");
    STEREOMAP_RETURN_IF_ERROR(each(*msg, m));
  }
  return Status::ok();
}

// Every message of one topic (checked for its type), in bag order, each added to the result by
// `append(message, out)`.
template <typename Msg, typename Out, typename Append>
Expected<std::vector<Out>> collect(const rosbag::Bag& bag, const std::string& path,
                                   const std::string& topic, const char* type, Append&& append) {
  std::vector<Out> out;
  Status st = for_each_message<Msg>(bag, path, topic, type,
                                    [&](const Msg& m, const rosbag::MessageInstance&) {
                                      append(m, out);
                                      return Status::ok();
                                    });
  if (!st) return st;
  return out;
}

// Writes one message recorded at `time`; rosbag's exceptions become an error naming the bag.
template <typename Msg>
Status write_message(rosbag::Bag& bag, const std::string& path, const std::string& topic,
                     const ::ros::Time& time, const Msg& msg) {
  return guarded(path, [&]() -> Status {
    bag.write(topic, time, msg);
    return Status::ok();
  });
}

}  // namespace

// ---------------------------------------------------------------------------------------------

struct BagReader::State {
  std::string path;
  rosbag::Bag bag;
  std::vector<BagTopic> topics;
  std::unique_ptr<rosbag::View> images;
  rosbag::View::iterator it;
  std::string left_topic;
};

BagReader::BagReader(std::unique_ptr<State> state) : state_(std::move(state)) {}
BagReader::BagReader(BagReader&&) noexcept = default;
BagReader& BagReader::operator=(BagReader&&) noexcept = default;
BagReader::~BagReader() = default;

Expected<BagReader> BagReader::open(const std::string& path) {
  auto state = std::make_unique<State>();
  state->path = path;
  try {
    state->bag.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    // A bag starts with its version line; one that has it but does not open was cut short (a
    // killed `rosbag record` leaves no index) or damaged.
    char head[13] = {};
    std::FILE* f = std::fopen(path.c_str(), "rb");
    const bool bag_header =
        f && std::fread(head, 1, sizeof head, f) == sizeof head &&
        std::string(head, sizeof head) == "#ROSBAG V2.0\n";
    if (f) std::fclose(f);
    if (bag_header) {
      return Status::error(path + ": a ROS 1 bag cut short or damaged (rosbag: " + e.what() +
                           "); `rosbag reindex` repairs a recording that was cut short");
    }
    return Status::error(path + ": not a ROS 1 bag (no '#ROSBAG V2.0' line at its start)");
  }
  Status st = guarded(path, [&]() -> Status {
    rosbag::View all(state->bag);
    std::map<std::string, BagTopic> by_name;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      BagTopic& t = by_name[c->topic];
      t.name = c->topic;
      if (t.type.empty()) t.type = c->datatype;
    }
    for (auto& [name, t] : by_name) {
      rosbag::View one(state->bag, rosbag::TopicQuery(name));
      t.messages = static_cast<long>(one.size());
      t.begin_ns = one.getBeginTime().toNSec();
      t.end_ns = one.getEndTime().toNSec();
      state->topics.push_back(t);
    }
    return Status::ok();
  });
  if (!st) return st;
  return BagReader(std::move(state));
}

const std::string& BagReader::path() const { return state_->path; }
const std::vector<BagTopic>& BagReader::topics() const { return state_->topics; }

std::string BagReader::type_of(const std::string& topic) const {
  for (const BagTopic& t : state_->topics) {
    if (t.name == topic) return t.type;
  }
  return {};
}

Expected<std::optional<CameraInfoMsg>> BagReader::first_camera_info(const std::string& topic) const {
  return guarded(state_->path, [&]() -> Expected<std::optional<CameraInfoMsg>> {
    std::optional<CameraInfoMsg> out;
    rosbag::View view(state_->bag, rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& m : view) {
      if (m.getDataType() != kCameraInfoType) {
        return Status::error(state_->path + ": " + topic + " carries " + m.getDataType() +
                             ", not " + kCameraInfoType);
      }
      auto msg = m.instantiate<sensor_msgs::CameraInfo>();
      if (!msg) return Status::error(state_->path + ": " + topic + ": cannot read a CameraInfo");
      out = from_ros(*msg);
      break;
    }
    return out;
  });
}

Expected<std::vector<PlanarPoseMsg>> BagReader::odometry(const std::string& topic) const {
  return guarded(state_->path, [&] {
    return collect<nav_msgs::Odometry, PlanarPoseMsg>(
        state_->bag, state_->path, topic, kOdometryType,
        [](const nav_msgs::Odometry& o, std::vector<PlanarPoseMsg>& out) {
          out.push_back(from_ros(o));
        });
  });
}

Expected<std::vector<TransformMsg>> BagReader::transforms(const std::string& topic) const {
  return guarded(state_->path, [&] {
    return collect<tf2_msgs::TFMessage, TransformMsg>(state_->bag, state_->path, topic, kTfType,
                                                      messages::append_from_ros);
  });
}

Status BagReader::start_images(const std::string& left_topic, const std::string& right_topic) {
  return guarded(state_->path, [&]() -> Status {
    state_->left_topic = left_topic;
    state_->images = std::make_unique<rosbag::View>(
        state_->bag, rosbag::TopicQuery(std::vector<std::string>{left_topic, right_topic}));
    state_->it = state_->images->begin();
    return Status::ok();
  });
}

Expected<std::optional<std::pair<bool, ImageMsg>>> BagReader::next_image() {
  using Result = std::optional<std::pair<bool, ImageMsg>>;
  if (!state_->images) return Status::error(state_->path + ": images were not started");
  return guarded(state_->path, [&]() -> Expected<Result> {
    if (state_->it == state_->images->end()) return Result{};
    Expected<Result> out = read_image(*state_->it);
    // Past a message that does not read too: the next call goes on with the one after it.
    ++state_->it;
    return out;
  });
}

Expected<std::optional<std::pair<bool, ImageMsg>>> BagReader::read_image(
    const rosbag::MessageInstance& m) const {
  using Result = std::optional<std::pair<bool, ImageMsg>>;
  const std::string where = state_->path + ": " + m.getTopic() + " at " +
                            std::to_string(m.getTime().toSec()) + " s";
  try {
    const bool left = m.getTopic() == state_->left_topic;
    ImageMsg out;
    if (m.getDataType() == kImageType) {
      auto msg = m.instantiate<sensor_msgs::Image>();
      if (!msg) return Status::error(where + ": cannot read an Image");
      out = from_ros(std::move(*msg));
    } else if (m.getDataType() == kCompressedType) {
      auto msg = m.instantiate<sensor_msgs::CompressedImage>();
      if (!msg) return Status::error(where + ": cannot read a CompressedImage");
      out = from_ros(std::move(*msg));
    } else {
      return Status::error(state_->path + ": " + m.getTopic() + " carries " + m.getDataType() +
                           ", not " + kImageType + " or " + kCompressedType);
    }
    return Result(std::pair<bool, ImageMsg>(left, std::move(out)));
  } catch (const std::exception& e) {
    return Status::error(where + ": " + e.what());
  }
}

// ---------------------------------------------------------------------------------------------

struct BagWriter::State {
  std::string path;    // what the user named
  std::string active;  // written while open, renamed to `path` by close(), as rosbag record does
  rosbag::Bag bag;
  bool open = false;
};

BagWriter::BagWriter(std::unique_ptr<State> state) : state_(std::move(state)) {}
BagWriter::BagWriter(BagWriter&&) noexcept = default;
BagWriter& BagWriter::operator=(BagWriter&&) noexcept = default;
BagWriter::~BagWriter() {
  if (state_ && state_->open) (void)close();
}

Expected<BagWriter> BagWriter::create(const std::string& path) {
  auto state = std::make_unique<State>();
  state->path = path;
  state->active = path + ".active";
  Status st = guarded(path, [&]() -> Status {
    state->bag.open(state->active, rosbag::bagmode::Write);
    state->open = true;
    return Status::ok();
  });
  if (!st) return st;
  return BagWriter(std::move(state));
}

Status BagWriter::write(const std::string& topic, const CameraInfoMsg& c) {
  sensor_msgs::CameraInfo msg;
  msg.header = header_of(c.stamp_ns, c.frame_id);
  msg.width = static_cast<std::uint32_t>(c.width);
  msg.height = static_cast<std::uint32_t>(c.height);
  msg.distortion_model = c.distortion_model;
  msg.D = c.D;
  for (int i = 0; i < 9; ++i) msg.K[i] = c.K[i];
  for (int i = 0; i < 9; ++i) msg.R[i] = c.R[i];
  for (int i = 0; i < 12; ++i) msg.P[i] = c.P[i];
  return write_message(state_->bag, state_->path, topic, msg.header.stamp, msg);
}

Status BagWriter::write(const std::string& topic, const ImageMsg& image) {
  return guarded(state_->path, [&]() -> Status {
    const std_msgs::Header header = header_of(image.stamp_ns, image.frame_id);
    if (image.compressed) {
      sensor_msgs::CompressedImage msg;
      msg.header = header;
      msg.format = image.encoding;
      msg.data = image.data;
      state_->bag.write(topic, header.stamp, msg);
    } else {
      sensor_msgs::Image msg;
      msg.header = header;
      msg.encoding = image.encoding;
      msg.width = static_cast<std::uint32_t>(image.width);
      msg.height = static_cast<std::uint32_t>(image.height);
      msg.step = static_cast<std::uint32_t>(image.step);
      msg.data = image.data;
      state_->bag.write(topic, header.stamp, msg);
    }
    return Status::ok();
  });
}

Status BagWriter::write_odometry(const std::string& topic, const PlanarPoseMsg& p,
                                 const std::string& frame_id, const std::string& child_frame_id,
                                 std::uint64_t record_ns) {
  nav_msgs::Odometry msg;
  msg.header = header_of(p.stamp_ns, frame_id);
  msg.child_frame_id = child_frame_id;
  msg.pose.pose.position.x = p.x_m;
  msg.pose.pose.position.y = p.y_m;
  msg.pose.pose.orientation = messages::quaternion_of_yaw(p.yaw_rad);
  return write_message(state_->bag, state_->path, topic,
                       record_ns ? to_time(record_ns) : msg.header.stamp, msg);
}

Status BagWriter::write(const std::string& topic, std::uint64_t stamp_ns,
                        const std::vector<TransformMsg>& transforms) {
  tf2_msgs::TFMessage msg;
  for (const TransformMsg& t : transforms) {
    geometry_msgs::TransformStamped x;
    x.header = header_of(t.stamp_ns, t.parent);
    x.child_frame_id = t.child;
    x.transform.translation.x = t.translation_m[0];
    x.transform.translation.y = t.translation_m[1];
    x.transform.translation.z = t.translation_m[2];
    x.transform.rotation.x = t.rotation_xyzw[0];
    x.transform.rotation.y = t.rotation_xyzw[1];
    x.transform.rotation.z = t.rotation_xyzw[2];
    x.transform.rotation.w = t.rotation_xyzw[3];
    msg.transforms.push_back(x);
  }
  return write_message(state_->bag, state_->path, topic, to_time(stamp_ns), msg);
}

Status BagWriter::write(const std::string& topic, const OccupancyGridMsg& g) {
  const nav_msgs::OccupancyGrid msg = to_ros(g);
  return write_message(state_->bag, state_->path, topic, msg.header.stamp, msg);
}

Status BagWriter::write(const std::string& topic, const PathMsg& p) {
  const nav_msgs::Path msg = to_ros(p);
  return write_message(state_->bag, state_->path, topic, msg.header.stamp, msg);
}

Status BagWriter::write(const std::string& topic, const SegmentsMarkerMsg& s) {
  const visualization_msgs::Marker msg = to_ros(s);
  return write_message(state_->bag, state_->path, topic, msg.header.stamp, msg);
}

Status BagWriter::close() {
  if (!state_ || !state_->open) return Status::ok();
  state_->open = false;
  Status st = guarded(state_->path, [&]() -> Status {
    state_->bag.close();
    return Status::ok();
  });
  if (!st) return st;
  if (std::rename(state_->active.c_str(), state_->path.c_str()) != 0) {
    return Status::error(state_->path + ": cannot rename " + state_->active + " to it");
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------

namespace {
// Every message of `topic` in the bag at `path`, converted by from_ros.
template <typename Msg, typename Out>
Expected<std::vector<Out>> read_all(const std::string& path, const std::string& topic,
                                    const char* type) {
  return guarded(path, [&] {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Read);
    return collect<Msg, Out>(bag, path, topic, type,
                             [](const Msg& m, std::vector<Out>& out) { out.push_back(from_ros(m)); });
  });
}
}  // namespace

Expected<std::vector<OccupancyGridMsg>> read_occupancy_grids(const std::string& path,
                                                             const std::string& topic) {
  return read_all<nav_msgs::OccupancyGrid, OccupancyGridMsg>(path, topic, "nav_msgs/OccupancyGrid");
}

Expected<std::vector<OccupancyGridUpdateMsg>> read_occupancy_grid_updates(
    const std::string& path, const std::string& topic) {
  return read_all<map_msgs::OccupancyGridUpdate, OccupancyGridUpdateMsg>(
      path, topic, "map_msgs/OccupancyGridUpdate");
}

Expected<std::vector<PathMsg>> read_paths(const std::string& path, const std::string& topic) {
  return read_all<nav_msgs::Path, PathMsg>(path, topic, "nav_msgs/Path");
}

Expected<std::vector<SegmentsMarkerMsg>> read_segment_markers(const std::string& path,
                                                              const std::string& topic) {
  return read_all<visualization_msgs::Marker, SegmentsMarkerMsg>(path, topic,
                                                                 "visualization_msgs/Marker");
}

}  // namespace stereomap::ros
