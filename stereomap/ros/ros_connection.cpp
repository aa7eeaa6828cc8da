// The C++17 side of the live node (see ros_connection.h): roscpp, message_filters and the
// generated messages, converted with the bag's own conversions (messages.h).

#include "stereomap/ros/ros_connection.h"

#include <cstdio>
#include <map>
#include <memory>

#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>

#include "stereomap/ros/messages.h"

namespace stereomap::ros {

namespace {

// The pair subscription for one image type (Image or CompressedImage).
template <typename Msg>
class PairSync {
 public:
  using Policy = message_filters::sync_policies::ApproximateTime<Msg, Msg>;
  PairSync(::ros::NodeHandle& nh, const RosConnectionOptions& o, const RosCallbacks& callbacks)
      : callbacks_(callbacks),
        left_(nh, o.topics.left_image, static_cast<std::uint32_t>(o.sync_queue)),
        right_(nh, o.topics.right_image, static_cast<std::uint32_t>(o.sync_queue)),
        sync_(Policy(static_cast<std::uint32_t>(o.sync_queue)), left_, right_) {
    sync_.getPolicy()->setMaxIntervalDuration(::ros::Duration(o.max_pair_interval_s));
    sync_.registerCallback(&PairSync::on_pair, this);
  }

 private:
  void on_pair(const boost::shared_ptr<const Msg>& l, const boost::shared_ptr<const Msg>& r) {
    // message_filters shares the messages with other subscribers: copy the pixels once.
    Msg left = *l, right = *r;
    callbacks_.on_pair(messages::from_ros(std::move(left)), messages::from_ros(std::move(right)));
  }

  const RosCallbacks& callbacks_;
  message_filters::Subscriber<Msg> left_, right_;
  message_filters::Synchronizer<Policy> sync_;
};

// XmlRpc values (the parameter server's) as YAML flow text: JSON, which YAML reads.
void append_json_string(const std::string& s, std::string& out) {
  out += '"';
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  out += '"';
}

Status append_yaml(XmlRpc::XmlRpcValue& v, const std::string& key, std::string& out) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      out += static_cast<bool>(v) ? "true" : "false";
      return Status::ok();
    case XmlRpc::XmlRpcValue::TypeInt:
      out += std::to_string(static_cast<int>(v));
      return Status::ok();
    case XmlRpc::XmlRpcValue::TypeDouble: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", static_cast<double>(v));
      out += buf;
      return Status::ok();
    }
    case XmlRpc::XmlRpcValue::TypeString:
      append_json_string(static_cast<std::string&>(v), out);
      return Status::ok();
    case XmlRpc::XmlRpcValue::TypeArray:
      out += '[';
      for (int i = 0; i < v.size(); ++i) {
        if (i) out += ", ";
        STEREOMAP_RETURN_IF_ERROR(append_yaml(v[i], key + "/" + std::to_string(i), out));
      }
      out += ']';
      return Status::ok();
    case XmlRpc::XmlRpcValue::TypeStruct: {
      out += '{';
      bool first = true;
      for (auto& [name, member] : v) {
        if (!first) out += ", ";
        first = false;
        append_json_string(name, out);
        out += ": ";
        STEREOMAP_RETURN_IF_ERROR(append_yaml(member, key + "/" + name, out));
      }
      out += '}';
      return Status::ok();
    }
    default:
      return Status::error("ROS parameter " + key + ": a date or binary value, not a number, "
                           "string, list or mapping");
  }
}

}  // namespace

struct RosConnection::State {
  RosConnectionOptions options;
  std::unique_ptr<::ros::NodeHandle> nh;
  std::unique_ptr<PairSync<sensor_msgs::Image>> raw_pairs;
  std::unique_ptr<PairSync<sensor_msgs::CompressedImage>> compressed_pairs;
  std::vector<::ros::Subscriber> subscribers;
  ::ros::Publisher map, map_updates, path, planes;
  std::unique_ptr<::ros::AsyncSpinner> spinner;
};

RosConnection::RosConnection(std::unique_ptr<State> state) : state_(std::move(state)) {}

RosConnection::~RosConnection() {
  if (state_->spinner) state_->spinner->stop();
  state_->subscribers.clear();
  state_->raw_pairs.reset();
  state_->compressed_pairs.reset();
  state_->nh.reset();
  ::ros::shutdown();
}

Expected<std::unique_ptr<RosConnection>> RosConnection::start(const RosConnectionOptions& options) {
  try {
    ::ros::M_string remappings(options.remappings.begin(), options.remappings.end());
    ::ros::init(remappings, options.node_name, ::ros::init_options::NoSigintHandler);
    if (!::ros::master::check()) {
      return Status::error("the ROS master at " + ::ros::master::getURI() +
                           " (ROS_MASTER_URI) does not answer: start roscore, or set "
                           "ROS_MASTER_URI to a running one");
    }
    auto state = std::make_unique<State>();
    state->options = options;
    state->nh = std::make_unique<::ros::NodeHandle>();
    state->map = state->nh->advertise<nav_msgs::OccupancyGrid>(options.map_topic, 1, /*latch=*/true);
    state->map_updates =
        state->nh->advertise<map_msgs::OccupancyGridUpdate>(options.map_updates_topic, 100);
    state->path = state->nh->advertise<nav_msgs::Path>(options.path_topic, 1, /*latch=*/true);
    state->planes = state->nh->advertise<visualization_msgs::Marker>(options.planes_topic, 10);
    return std::unique_ptr<RosConnection>(new RosConnection(std::move(state)));
  } catch (const std::exception& e) {
    return Status::error(std::string("roscpp: ") + e.what());
  }
}

std::string RosConnection::master_uri() const { return ::ros::master::getURI(); }

Expected<std::string> RosConnection::private_parameters_yaml() const {
  try {
    ::ros::NodeHandle private_nh("~");
    XmlRpc::XmlRpcValue all;
    if (!private_nh.getParam("", all) || all.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      return std::string("{}");
    }
    std::string out;
    STEREOMAP_RETURN_IF_ERROR(append_yaml(all, private_nh.getNamespace(), out));
    return out;
  } catch (const std::exception& e) {
    return Status::error("ROS parameters: " + std::string(e.what()));
  }
}

Status RosConnection::subscribe(const RosCallbacks& callbacks) {
  State& s = *state_;
  const BagTopicOptions& t = s.options.topics;
  try {
    auto ends_with = [](const std::string& a, const std::string& b) {
      return a.size() >= b.size() && a.compare(a.size() - b.size(), b.size(), b) == 0;
    };
    if (ends_with(t.left_image, "/compressed")) {
      s.compressed_pairs =
          std::make_unique<PairSync<sensor_msgs::CompressedImage>>(*s.nh, s.options, callbacks);
    } else {
      s.raw_pairs = std::make_unique<PairSync<sensor_msgs::Image>>(*s.nh, s.options, callbacks);
    }
    for (bool right : {false, true}) {
      s.subscribers.push_back(s.nh->subscribe<sensor_msgs::CameraInfo>(
          right ? t.right_info : t.left_info, 5,
          boost::function<void(const sensor_msgs::CameraInfo::ConstPtr&)>(
              [&callbacks, right](const sensor_msgs::CameraInfo::ConstPtr& m) {
                callbacks.on_camera_info(right, messages::from_ros(*m));
              })));
    }
    s.subscribers.push_back(s.nh->subscribe<nav_msgs::Odometry>(
        t.odom, 100,
        boost::function<void(const nav_msgs::Odometry::ConstPtr&)>(
            [&callbacks](const nav_msgs::Odometry::ConstPtr& m) {
              callbacks.on_odometry(messages::from_ros(*m));
            })));
    s.subscribers.push_back(s.nh->subscribe<tf2_msgs::TFMessage>(
        t.tf_static, 10,
        boost::function<void(const tf2_msgs::TFMessage::ConstPtr&)>(
            [&callbacks](const tf2_msgs::TFMessage::ConstPtr& m) {
              std::vector<TransformMsg> out;
              messages::append_from_ros(*m, out);
              callbacks.on_tf_static(std::move(out));
            })));
    // One thread: callbacks come in arrival order and never run at the same time.
    s.spinner = std::make_unique<::ros::AsyncSpinner>(1);
    s.spinner->start();
    return Status::ok();
  } catch (const std::exception& e) {
    return Status::error("roscpp: " + std::string(e.what()));
  }
}

void RosConnection::publish(const OccupancyGridMsg& map) { state_->map.publish(messages::to_ros(map)); }
void RosConnection::publish(const OccupancyGridUpdateMsg& update) {
  state_->map_updates.publish(messages::to_ros(update));
}
void RosConnection::publish(const PathMsg& path) { state_->path.publish(messages::to_ros(path)); }
void RosConnection::publish(const SegmentsMarkerMsg& planes) {
  state_->planes.publish(messages::to_ros(planes));
}

}  // namespace stereomap::ros
