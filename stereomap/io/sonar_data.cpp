#include "stereomap/io/sonar_data.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "stereomap/core/files.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kMagic = "# stereomap-sd ";
constexpr std::string_view kSensors = "# sensors x_mm y_mm yaw_deg:";

void append_fixed(std::string& out, double v, int decimals) {
  char buf[48];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  out.append(buf, r.ptr);
}

void append_int(std::string& out, long v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// Splits on blanks; numbers parsed with from_chars (locale-independent).
std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r') ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

template <typename T>
bool parse(std::string_view t, T& v) {
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  return r.ec == std::errc() && r.ptr == t.data() + t.size();
}

}  // namespace

std::string format_sd_frame(const SdFrame& f) {
  std::string out;
  append_int(out, f.frame);
  out += ' ';
  append_fixed(out, f.robot.x_mm, 1);
  out += ' ';
  append_fixed(out, f.robot.y_mm, 1);
  out += ' ';
  double deg = rad_to_deg(wrap_angle(f.robot.theta_rad));
  if (deg < 0) deg += 360;
  if (deg >= 359.995) deg = 0;  // would print as 360.00
  append_fixed(out, deg, 2);
  for (double r : f.ranges_mm) {
    out += ' ';
    append_int(out, std::isfinite(r) && r > 0 ? std::lround(r) : 0L);
  }
  out += '\n';
  return out;
}

Expected<SonarDataWriter> SonarDataWriter::create(
    const fs::path& path, const std::vector<mapping::SonarSensor>& sensors) {
  if (sensors.empty() || sensors.size() > 64) {
    return Status::error(path.string() + ": needs 1 to 64 sonar sensors");
  }
  SonarDataWriter w;
  w.path_ = path;
  w.sensors_ = sensors.size();
  w.file_.reset(std::fopen(path.c_str(), "wb"));
  if (!w.file_) {
    return Status::error(path.string() + ": cannot open for writing: " + std::strerror(errno));
  }
  std::string header(kMagic);
  header += "1 sonars=";
  append_int(header, static_cast<long>(sensors.size()));
  header += " units: frame index, robot x y in mm, theta in degrees 0-360, ranges in mm, "
            "0 = no echo\n";
  header += kSensors;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    header += i ? ";" : " ";
    append_fixed(header, sensors[i].x_mm, 1);
    header += ' ';
    append_fixed(header, sensors[i].y_mm, 1);
    header += ' ';
    append_fixed(header, rad_to_deg(sensors[i].yaw_rad), 2);
  }
  header += '\n';
  if (std::fwrite(header.data(), 1, header.size(), w.file_.get()) != header.size() ||
      std::fflush(w.file_.get()) != 0) {
    return Status::error(path.string() + ": write failed: " + std::strerror(errno));
  }
  return w;
}

Status SonarDataWriter::write(const SdFrame& frame) {
  if (!file_) return Status::error(path_.string() + ": writer is closed");
  if (failed_) return Status::error(path_.string() + ": an earlier write failed");
  if (frame.ranges_mm.size() != sensors_) {
    return Status::error(path_.string() + ": frame " + std::to_string(frame.frame) + " has " +
                         std::to_string(frame.ranges_mm.size()) + " ranges, the file " +
                         std::to_string(sensors_));
  }
  const std::string text = format_sd_frame(frame);
  if (std::fwrite(text.data(), 1, text.size(), file_.get()) != text.size() ||
      std::fflush(file_.get()) != 0) {
    failed_ = true;
    return Status::error(path_.string() + ": write failed: " + std::strerror(errno));
  }
  ++frames_;
  return Status::ok();
}

Status SonarDataWriter::close() {
  if (!file_) return Status::ok();
  const bool ok = std::fflush(file_.get()) == 0;
  const bool closed = std::fclose(file_.release()) == 0;
  if (!ok || !closed) return Status::error(path_.string() + ": close failed");
  return Status::ok();
}

Expected<SdFile> read_sonar_data(const fs::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  const std::string name = path.string();
  const std::string_view all = *bytes;
  SdFile file;
  long sonars = -1;
  bool have_sensors = false;
  std::size_t start = 0;
  int number = 0;
  while (start < all.size()) {
    const std::size_t nl = all.find('\n', start);
    const bool terminated = nl != std::string_view::npos;
    const std::string_view line =
        all.substr(start, terminated ? nl - start : std::string_view::npos);
    start = terminated ? nl + 1 : all.size();
    ++number;
    auto fail = [&](const std::string& what) {
      return Status::error(name + ":" + std::to_string(number) + ": " + what);
    };
    if (number == 1) {
      if (!line.starts_with(kMagic)) {
        return fail("not a stereomap .sd file (no '# stereomap-sd 1' header)");
      }
      const auto t = tokens(line.substr(kMagic.size()));
      long version = 0;
      if (t.empty() || !parse(t[0], version) || version != 1) {
        return fail("unsupported .sd version (this reader knows version 1)");
      }
      for (std::string_view tok : t) {
        if (tok.starts_with("sonars=") && !parse(tok.substr(7), sonars)) sonars = -1;
      }
      if (sonars < 1 || sonars > 64) return fail("header needs sonars=N with N in 1..64");
      continue;
    }
    if (line.starts_with(kSensors)) {
      if (!terminated) {
        file.truncated = true;
        file.truncation = name + ":" + std::to_string(number) + ": header line is incomplete";
        break;
      }
      std::string_view rest = line.substr(kSensors.size());
      while (!rest.empty()) {
        const std::size_t semi = rest.find(';');
        const auto t = tokens(rest.substr(0, semi));
        rest = semi == std::string_view::npos ? std::string_view{} : rest.substr(semi + 1);
        mapping::SonarSensor s;
        double yaw_deg = 0;
        if (t.size() != 3 || !parse(t[0], s.x_mm) || !parse(t[1], s.y_mm) ||
            !parse(t[2], yaw_deg)) {
          return fail("expected 'x_mm y_mm yaw_deg' per sensor, separated by ';'");
        }
        s.yaw_rad = deg_to_rad(yaw_deg);
        file.sensors.push_back(s);
      }
      if (static_cast<long>(file.sensors.size()) != sonars) {
        return fail("lists " + std::to_string(file.sensors.size()) + " sensors, header says " +
                    std::to_string(sonars));
      }
      have_sensors = true;
      continue;
    }
    if (line.starts_with('#')) continue;
    if (!terminated) {
      // A frame whose line was being written when the run stopped.
      file.truncated = true;
      file.truncation = name + ":" + std::to_string(number) + ": last line is incomplete (dropped)";
      break;
    }
    const auto t = tokens(line);
    if (t.empty()) continue;
    if (!have_sensors) return fail("frame before the '# sensors' header line");
    if (static_cast<long>(t.size()) != 4 + sonars) {
      return fail("expected frame, x_mm, y_mm, theta_deg and " + std::to_string(sonars) +
                  " ranges (" + std::to_string(4 + sonars) + " fields), found " +
                  std::to_string(t.size()));
    }
    SdFrame f;
    double deg = 0;
    if (!parse(t[0], f.frame) || !parse(t[1], f.robot.x_mm) || !parse(t[2], f.robot.y_mm) ||
        !parse(t[3], deg) || !std::isfinite(f.robot.x_mm) || !std::isfinite(f.robot.y_mm) ||
        !std::isfinite(deg)) {
      return fail("frame index and pose must be numbers");
    }
    f.robot.theta_rad = wrap_angle(deg_to_rad(deg));
    for (std::size_t k = 0; k < static_cast<std::size_t>(sonars); ++k) {
      double r = 0;
      if (!parse(t[4 + k], r) || !std::isfinite(r) || r < 0) {
        return fail("range " + std::to_string(k) + " must be a number >= 0");
      }
      f.ranges_mm.push_back(r);
    }
    file.frames.push_back(std::move(f));
  }
  if (number == 0) return Status::error(name + ": empty file (no '# stereomap-sd 1' header)");
  if (!have_sensors && !file.truncated) {
    return Status::error(name + ": no '# sensors' header line");
  }
  return file;
}

}  // namespace stereomap::io
