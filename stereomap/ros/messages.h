#pragma once
// ROS 1 messages to bag_file.h's plain structs and back: the one copy of each conversion, used
// by the bag reader and writer (bag_file.cpp) and by the live node's roscpp side
// (ros_connection.cpp). Includes ROS headers, so only C++17 files include it (bag_file.h says
// why); the rest of stereomap sees the structs.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <map_msgs/OccupancyGridUpdate.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>
#include <tf2_msgs/TFMessage.h>
#include <visualization_msgs/Marker.h>

#include "stereomap/ros/bag_file.h"

namespace stereomap::ros::messages {

inline ::ros::Time to_time(std::uint64_t ns) {
  // rosbag refuses messages stamped before ros::TIME_MIN (1 ns); 0 means "no stamp" in ROS.
  ::ros::Time t;
  t.fromNSec(ns == 0 ? 1 : ns);
  return t;
}

/// A std_msgs/Header of this stamp (0: none, see to_time) and frame.
inline std_msgs::Header header_of(std::uint64_t stamp_ns, const std::string& frame_id) {
  std_msgs::Header h;
  h.stamp = to_time(stamp_ns);
  h.frame_id = frame_id;
  return h;
}

/// A plain struct's stamp_ns and frame_id from a message's header.
template <typename Plain>
void read_header(const std_msgs::Header& h, Plain& out) {
  out.stamp_ns = h.stamp.toNSec();
  out.frame_id = h.frame_id;
}

inline MapHeader map_header_of(const std_msgs::Header& h) { return {h.stamp.toNSec(), h.frame_id}; }

inline double yaw_of(double x, double y, double z, double w) {
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

inline geometry_msgs::Quaternion quaternion_of_yaw(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

inline CameraInfoMsg from_ros(const sensor_msgs::CameraInfo& msg) {
  CameraInfoMsg c;
  read_header(msg.header, c);
  c.width = static_cast<int>(msg.width);
  c.height = static_cast<int>(msg.height);
  c.distortion_model = msg.distortion_model;
  c.D = msg.D;
  for (int i = 0; i < 9; ++i) c.K[i] = msg.K[i];
  for (int i = 0; i < 9; ++i) c.R[i] = msg.R[i];
  for (int i = 0; i < 12; ++i) c.P[i] = msg.P[i];
  return c;
}

/// Moves the pixels out of `msg` (a bag's instantiated message is not needed after).
inline ImageMsg from_ros(sensor_msgs::Image&& msg) {
  ImageMsg out;
  read_header(msg.header, out);
  out.encoding = msg.encoding;
  out.width = static_cast<int>(msg.width);
  out.height = static_cast<int>(msg.height);
  out.step = static_cast<int>(msg.step);
  out.data = std::move(msg.data);
  return out;
}

inline ImageMsg from_ros(sensor_msgs::CompressedImage&& msg) {
  ImageMsg out;
  read_header(msg.header, out);
  out.compressed = true;
  out.encoding = msg.format;
  out.data = std::move(msg.data);
  return out;
}

inline PlanarPoseMsg from_ros(const nav_msgs::Odometry& o) {
  const auto& q = o.pose.pose.orientation;
  return {o.header.stamp.toNSec(), o.pose.pose.position.x, o.pose.pose.position.y,
          yaw_of(q.x, q.y, q.z, q.w)};
}

inline void append_from_ros(const tf2_msgs::TFMessage& m, std::vector<TransformMsg>& out) {
  for (const auto& t : m.transforms) {
    TransformMsg x;
    x.stamp_ns = t.header.stamp.toNSec();
    x.parent = t.header.frame_id;
    x.child = t.child_frame_id;
    x.translation_m = {t.transform.translation.x, t.transform.translation.y,
                       t.transform.translation.z};
    x.rotation_xyzw = {t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                       t.transform.rotation.w};
    out.push_back(x);
  }
}

inline nav_msgs::OccupancyGrid to_ros(const OccupancyGridMsg& g) {
  nav_msgs::OccupancyGrid msg;
  msg.header = header_of(g.stamp_ns, g.frame_id);
  msg.info.map_load_time = msg.header.stamp;
  msg.info.resolution = static_cast<float>(g.resolution_m);
  msg.info.width = static_cast<std::uint32_t>(g.width);
  msg.info.height = static_cast<std::uint32_t>(g.height);
  msg.info.origin.position.x = g.origin_x_m;
  msg.info.origin.position.y = g.origin_y_m;
  msg.info.origin.orientation.w = 1.0;
  msg.data = g.data;
  return msg;
}

inline OccupancyGridMsg from_ros(const nav_msgs::OccupancyGrid& m) {
  return {map_header_of(m.header), m.info.resolution,
          static_cast<int>(m.info.width), static_cast<int>(m.info.height),
          m.info.origin.position.x, m.info.origin.position.y, m.data};
}

inline map_msgs::OccupancyGridUpdate to_ros(const OccupancyGridUpdateMsg& u) {
  map_msgs::OccupancyGridUpdate msg;
  msg.header = header_of(u.stamp_ns, u.frame_id);
  msg.x = u.x;
  msg.y = u.y;
  msg.width = static_cast<std::uint32_t>(u.width);
  msg.height = static_cast<std::uint32_t>(u.height);
  msg.data = u.data;
  return msg;
}

inline OccupancyGridUpdateMsg from_ros(const map_msgs::OccupancyGridUpdate& m) {
  return {map_header_of(m.header), m.x, m.y, static_cast<int>(m.width),
          static_cast<int>(m.height), m.data};
}

inline nav_msgs::Path to_ros(const PathMsg& p) {
  nav_msgs::Path msg;
  msg.header = header_of(p.stamp_ns, p.frame_id);
  for (const PlanarPoseMsg& pose : p.poses) {
    geometry_msgs::PoseStamped ps;
    ps.header = header_of(pose.stamp_ns, p.frame_id);
    ps.pose.position.x = pose.x_m;
    ps.pose.position.y = pose.y_m;
    ps.pose.orientation = quaternion_of_yaw(pose.yaw_rad);
    msg.poses.push_back(ps);
  }
  return msg;
}

inline PathMsg from_ros(const nav_msgs::Path& m) {
  PathMsg p;
  read_header(m.header, p);
  for (const auto& ps : m.poses) {
    const auto& q = ps.pose.orientation;
    p.poses.push_back({ps.header.stamp.toNSec(), ps.pose.position.x, ps.pose.position.y,
                       yaw_of(q.x, q.y, q.z, q.w)});
  }
  return p;
}

inline visualization_msgs::Marker to_ros(const SegmentsMarkerMsg& s) {
  visualization_msgs::Marker msg;
  msg.header = header_of(s.stamp_ns, s.frame_id);
  msg.ns = s.ns;
  msg.id = s.id;
  msg.type = visualization_msgs::Marker::LINE_LIST;
  msg.action = visualization_msgs::Marker::ADD;
  msg.pose.orientation.w = 1.0;
  msg.scale.x = 0.05;  // line width, metres: half a default cell
  msg.color.r = 1.0f;
  msg.color.g = 0.3f;
  msg.color.a = 1.0f;
  for (const auto& seg : s.segments) {
    geometry_msgs::Point a, b;
    a.x = seg[0];
    a.y = seg[1];
    b.x = seg[2];
    b.y = seg[3];
    msg.points.push_back(a);
    msg.points.push_back(b);
  }
  return msg;
}

inline SegmentsMarkerMsg from_ros(const visualization_msgs::Marker& m) {
  SegmentsMarkerMsg s;
  read_header(m.header, s);
  s.ns = m.ns;
  s.id = m.id;
  for (std::size_t i = 0; i + 1 < m.points.size(); i += 2) {
    s.segments.push_back({m.points[i].x, m.points[i].y, m.points[i + 1].x, m.points[i + 1].y});
  }
  return s;
}

}  // namespace stereomap::ros::messages
