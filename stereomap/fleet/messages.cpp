#include "stereomap/fleet/messages.h"

#include <charconv>
#include <chrono>
#include <cmath>

#include "stereomap/core/field_text.h"
#include "stereomap/core/number_text.h"

namespace stereomap::fleet {

namespace {

constexpr std::string_view kRobotsPrefix = "stereomap/robots/";
constexpr std::string_view kFrameMagic = "stereomap-frame 1 ";
constexpr const char* kInfoFormat = "stereomap-robot/1";

// `key=VALUE` from a space-separated header line; false when absent or not a number.
template <typename T>
bool header_value(std::string_view line, std::string_view key, T& out) {
  std::size_t at = 0;
  while (at < line.size()) {
    const std::size_t end = std::min(line.find(' ', at), line.size());
    const std::string_view field = line.substr(at, end - at);
    if (field.size() > key.size() && field.starts_with(key) && field[key.size()] == '=') {
      const std::string_view v = field.substr(key.size() + 1);
      const auto r = std::from_chars(v.data(), v.data() + v.size(), out);
      return r.ec == std::errc() && r.ptr == v.data() + v.size();
    }
    at = end + 1;
  }
  return false;
}

// `'text'` for a message (GCC 12 warns, wrongly, about "'" + std::string: -Wrestrict).
std::string quoted(std::string_view text) {
  std::string out = "'";
  out += field_text(text);
  out += '\'';
  return out;
}

}  // namespace

Expected<BrokerAddress> parse_broker_url(std::string_view url) {
  BrokerAddress a;
  std::string_view rest = url;
  if (rest.starts_with("mqtt://")) {
    rest.remove_prefix(7);
  } else if (rest.starts_with("mqtts://")) {
    rest.remove_prefix(8);
    a.tls = true;
    a.port = 8883;
  } else {
    return Status::error(quoted(url) + ": expected mqtt://HOST:PORT or mqtts://HOST:PORT");
  }
  if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  const std::size_t colon = rest.rfind(':');
  std::string_view host = rest.substr(0, colon);
  if (colon != std::string_view::npos) {
    const std::string_view port = rest.substr(colon + 1);
    int p = 0;
    const auto r = std::from_chars(port.data(), port.data() + port.size(), p);
    if (r.ec != std::errc() || r.ptr != port.data() + port.size() || p < 1 || p > 65535) {
      return Status::error(quoted(url) + ": the port must be a number in [1, 65535]");
    }
    a.port = p;
  }
  if (host.empty() || host.find_first_of("/@?# ") != std::string_view::npos) {
    return Status::error(quoted(url) + ": expected mqtt://HOST:PORT (no host, or a "
                         "path, user or query in it)");
  }
  a.host = std::string(host);
  return a;
}

Status validate_robot_id(std::string_view id) {
  if (id.empty() || id.size() > 64) {
    return Status::error("robot id " + quoted(id) + ": must be 1 to 64 characters");
  }
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) {
      return Status::error("robot id " + quoted(id) +
                           ": only letters, digits, '_' and '-' (it is a topic level and a folder)");
    }
  }
  return Status::ok();
}

std::string frames_topic(std::string_view robot_id) {
  return std::string(kRobotsPrefix) + std::string(robot_id) + "/frames";
}

std::string info_topic(std::string_view robot_id) {
  return std::string(kRobotsPrefix) + std::string(robot_id) + "/info";
}

TopicParts parse_topic(std::string_view topic) {
  TopicParts parts;
  if (!topic.starts_with(kRobotsPrefix)) return parts;
  topic.remove_prefix(kRobotsPrefix.size());
  const std::size_t slash = topic.find('/');
  if (slash == std::string_view::npos) return parts;
  const std::string_view id = topic.substr(0, slash);
  const std::string_view leaf = topic.substr(slash + 1);
  if (!validate_robot_id(id)) return parts;
  parts.robot_id = std::string(id);
  if (leaf == "frames") parts.kind = TopicParts::Kind::kFrames;
  if (leaf == "info") parts.kind = TopicParts::Kind::kInfo;
  return parts;
}

std::string encode_frame(const FrameMessage& m) {
  std::string out(kFrameMagic);
  out += "seq=" + std::to_string(m.seq) + " resolution_mm=" + exact_number_text(m.resolution_mm) +
         " sent_us=" + std::to_string(m.sent_us) + "\n";
  out += io::format_cd_frame(m.frame);
  return out;
}

Expected<FrameMessage> decode_frame(std::string_view payload, const std::string& name) {
  const std::size_t eol = payload.find('\n');
  if (!payload.starts_with(kFrameMagic) || eol == std::string_view::npos) {
    return Status::error(name + ": not a stereomap frame (no 'stereomap-frame 1' first line)");
  }
  const std::string_view header = payload.substr(0, eol);
  FrameMessage m;
  if (!header_value(header, "seq", m.seq) || m.seq < 0) {
    return Status::error(name + ": seq must be a whole number >= 0");
  }
  if (!header_value(header, "resolution_mm", m.resolution_mm) ||
      !(m.resolution_mm >= 10 && m.resolution_mm <= 1000)) {
    return Status::error(name + ": resolution_mm must be a number in [10, 1000]");
  }
  if (!header_value(header, "sent_us", m.sent_us)) m.sent_us = 0;
  // The records are read by the .cd reader itself, under a header of its own.
  const std::string cd = "# stereomap-cd 1 resolution_mm=" + exact_number_text(m.resolution_mm) +
                         "\n" + std::string(payload.substr(eol + 1));
  auto file = io::parse_plane_data(cd, name);
  if (!file) return file.status();
  if (file->truncated || file->frames.size() != 1) {
    return Status::error(name + ": the payload must hold exactly one whole frame (it holds " +
                         std::to_string(file->frames.size()) +
                         (file->truncated ? " and an incomplete record)" : ")"));
  }
  m.frame = std::move(file->frames.front());
  return m;
}

std::string encode_info(const RobotInfo& info) {
  nlohmann::json j;
  j["format"] = kInfoFormat;
  j["robot_id"] = info.robot_id;
  j["resolution_mm"] = info.resolution_mm;
  j["fleet_pose"] = {{"x_mm", info.fleet_pose.x_mm},
                     {"y_mm", info.fleet_pose.y_mm},
                     {"theta_deg", rad_to_deg(info.fleet_pose.theta_rad)}};
  j["settings"] = info.settings;
  return j.dump();
}

Expected<RobotInfo> decode_info(std::string_view payload, const std::string& name) {
  const nlohmann::json j = nlohmann::json::parse(payload, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return Status::error(name + ": not a JSON object");
  auto number = [&](const nlohmann::json& o, const char* key, double& out) -> Status {
    if (!o.contains(key) || !o[key].is_number() || !std::isfinite(o[key].get<double>())) {
      return Status::error(name + ": " + key + " must be a number");
    }
    out = o[key].get<double>();
    return Status::ok();
  };
  if (!j.contains("format") || j["format"] != kInfoFormat) {
    return Status::error(name + std::string(": format must be ") + kInfoFormat);
  }
  RobotInfo info;
  if (!j.contains("robot_id") || !j["robot_id"].is_string()) {
    return Status::error(name + ": robot_id must be a string");
  }
  info.robot_id = j["robot_id"].get<std::string>();
  STEREOMAP_RETURN_IF_ERROR(validate_robot_id(info.robot_id).with_context(name));
  STEREOMAP_RETURN_IF_ERROR(number(j, "resolution_mm", info.resolution_mm));
  if (!(info.resolution_mm >= 10 && info.resolution_mm <= 1000)) {
    return Status::error(name + ": resolution_mm must be in [10, 1000]");
  }
  if (!j.contains("fleet_pose") || !j["fleet_pose"].is_object()) {
    return Status::error(name + ": fleet_pose must be an object");
  }
  const nlohmann::json& p = j["fleet_pose"];
  double theta_deg = 0;
  STEREOMAP_RETURN_IF_ERROR(number(p, "x_mm", info.fleet_pose.x_mm));
  STEREOMAP_RETURN_IF_ERROR(number(p, "y_mm", info.fleet_pose.y_mm));
  STEREOMAP_RETURN_IF_ERROR(number(p, "theta_deg", theta_deg));
  if (std::abs(info.fleet_pose.x_mm) > 1e8 || std::abs(info.fleet_pose.y_mm) > 1e8) {
    return Status::error(name + ": fleet_pose is more than 100 km from the origin");
  }
  info.fleet_pose.theta_rad = deg_to_rad(theta_deg);
  if (j.contains("settings")) info.settings = j["settings"];
  return info;
}

Expected<Pose2D> parse_fleet_pose(std::string_view text) {
  double v[3] = {0, 0, 0};
  std::string_view rest = text;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = k < 2 ? rest.find(',') : rest.size();
    if (comma == std::string_view::npos) break;
    const std::string_view field = rest.substr(0, comma);
    const auto r = std::from_chars(field.data(), field.data() + field.size(), v[k]);
    if (field.empty() || r.ec != std::errc() || r.ptr != field.data() + field.size() ||
        !std::isfinite(v[k])) {
      break;
    }
    if (k == 2) {
      if (std::abs(v[0]) > 1e8 || std::abs(v[1]) > 1e8) {
        return Status::error(quoted(text) + ": more than 100 km from the origin");
      }
      return Pose2D{v[0], v[1], deg_to_rad(v[2])};
    }
    rest = rest.substr(comma + 1);
  }
  return Status::error(quoted(text) + ": expected X_MM,Y_MM,THETA_DEG (three numbers)");
}

mapping::CellIndex to_fleet_cell(mapping::CellIndex robot_cell, const Pose2D& fleet_pose,
                                 const mapping::GridGeometry& geometry) {
  return geometry.cell_of(fleet_pose.apply(geometry.centre_of(robot_cell)));
}

std::int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace stereomap::fleet
