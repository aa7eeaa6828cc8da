#pragma once
// What robots and the master say to each other through an MQTT broker (docs/fleet.md): the
// topics, a frame's payload (a `.cd` frame with the robot's sequence number) and the robot's
// description. Plain text and JSON, so that `mosquitto_sub -v` shows a fleet at work. No
// network code here: these are the formats, tested on their own.

#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "stereomap/core/geometry.h"
#include "stereomap/core/status.h"
#include "stereomap/io/plane_data.h"

namespace stereomap::fleet {

/// Where a broker is: `mqtt://HOST:PORT` (port 1883 when left out) or `mqtts://HOST:PORT`
/// (TLS, port 8883 when left out).
struct BrokerAddress {
  std::string host;
  int port = 1883;
  bool tls = false;
};

/// Parses a broker URL; errors name the URL and the rule (`--broker`, say, is the caller's).
[[nodiscard]] Expected<BrokerAddress> parse_broker_url(std::string_view url);

/// A robot id is 1 to 64 of [A-Za-z0-9_-]: it is a topic level and a folder name, so MQTT's
/// wildcards, '/' and anything a file system treats specially are refused.
[[nodiscard]] Status validate_robot_id(std::string_view id);

/// `stereomap/robots/ID/frames` (QoS 1, one message per frame).
std::string frames_topic(std::string_view robot_id);
/// `stereomap/robots/ID/info` (QoS 1, retained, once per run).
std::string info_topic(std::string_view robot_id);
/// What the master subscribes to: `stereomap/robots/+/frames` and `…/+/info`.
inline constexpr const char* kFramesFilter = "stereomap/robots/+/frames";
inline constexpr const char* kInfoFilter = "stereomap/robots/+/info";

/// A topic's kind and robot id, as the master reads it.
struct TopicParts {
  enum class Kind { kFrames, kInfo, kOther } kind = Kind::kOther;
  std::string robot_id;
};
TopicParts parse_topic(std::string_view topic);

/// One frame as published: the robot's sequence number (0, 1, … in the order of its map.cd),
/// the cell size, when it was sent (for the latency figures) and the frame's records.
struct FrameMessage {
  std::int64_t seq = 0;
  double resolution_mm = 100.0;
  std::int64_t sent_us = 0;  ///< microseconds since the Unix epoch at the robot; 0 = not known
  io::CdFrame frame;
};

/// The payload: one line `stereomap-frame 1 seq=N resolution_mm=R sent_us=T`, then the frame's
/// `.cd` records exactly as map.cd holds them.
std::string encode_frame(const FrameMessage& message);

/// Reads a payload back; errors name `name` (the topic) and what is wrong. Exactly one whole
/// frame must follow the first line.
[[nodiscard]] Expected<FrameMessage> decode_frame(std::string_view payload,
                                                  const std::string& name);

/// The robot's description, retained on its info topic: who it is, its cell size, where it
/// started in the fleet frame, and its rig and mount (the settings of summary.json).
struct RobotInfo {
  std::string robot_id;
  double resolution_mm = 100.0;
  Pose2D fleet_pose;          ///< the robot's world frame in the fleet frame (mm, radians)
  nlohmann::json settings;    ///< the run's settings (rig, mount, configuration); may be null
};

std::string encode_info(const RobotInfo& info);
[[nodiscard]] Expected<RobotInfo> decode_info(std::string_view payload, const std::string& name);

/// Parses `X_MM,Y_MM,THETA_DEG` (`--fleet-pose`).
[[nodiscard]] Expected<Pose2D> parse_fleet_pose(std::string_view text);

/// A robot's cell (i, j) of its own world frame in the fleet frame: the cell holding the image
/// of its centre under `fleet_pose` (exact for whole-cell shifts and multiples of 90°).
mapping::CellIndex to_fleet_cell(mapping::CellIndex robot_cell, const Pose2D& fleet_pose,
                                 const mapping::GridGeometry& geometry);

/// Microseconds since the Unix epoch, for `sent_us`.
std::int64_t now_us();

}  // namespace stereomap::fleet
