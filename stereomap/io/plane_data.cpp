#include "stereomap/io/plane_data.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>

#include "stereomap/core/files.h"

namespace stereomap::io {

namespace fs = std::filesystem;

namespace {

// |v| <= kMaxCellIndex, without std::abs: a field of -2^63 parses, and its absolute value is
// undefined (UBSan, the plane_data replay's 10^6 mutants: finding 19).
bool in_cell_range(long v) { return v >= -mapping::kMaxCellIndex && v <= mapping::kMaxCellIndex; }

constexpr std::string_view kMagic = "# stereomap-cd ";
constexpr std::string_view kFreeTag = "#free";
// A reader's bound on one #free line's cells. A frame's misses lie on its rays within the
// raster window (mapping::RasterOptions, 20 m): at 100 mm cells at most 400² = 160,000, and a
// 60° view 20 m deep in 10 mm cells, the finest grid, holds about 2.1 million.
constexpr std::size_t kMaxFreeCells = std::size_t{1} << 22;

void append_int(std::string& out, long v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_probability(std::string& out, double p) {
  char buf[32];
  const double clamped = std::isfinite(p) ? std::min(1.0, std::max(0.0, p)) : 1.0;
  const auto r = std::to_chars(buf, buf + sizeof buf, clamped, std::chars_format::fixed, 4);
  out.append(buf, r.ptr);
}

int whole_degrees(double theta_rad) {
  long d = std::lround(rad_to_deg(wrap_angle(theta_rad)));
  d %= 360;
  if (d < 0) d += 360;
  return static_cast<int>(d);
}

int round_to_int(double v) {
  if (!std::isfinite(v)) return -1;
  const double r = std::round(v);
  if (r > std::numeric_limits<int>::max()) return std::numeric_limits<int>::max();
  if (r < std::numeric_limits<int>::min()) return std::numeric_limits<int>::min();
  return static_cast<int>(r);
}

// Tokenizer over one line: integers and decimals separated by blanks.
class Fields {
 public:
  explicit Fields(std::string_view s) : s_(s) {}
  bool next_int(long& v) {
    skip();
    const auto r = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
    if (r.ec != std::errc() || !boundary(r.ptr)) return false;
    pos_ = static_cast<std::size_t>(r.ptr - s_.data());
    return true;
  }
  bool next_double(double& v) {
    skip();
    const auto r = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
    if (r.ec != std::errc() || !boundary(r.ptr)) return false;
    pos_ = static_cast<std::size_t>(r.ptr - s_.data());
    return true;
  }
  bool at_end() {
    skip();
    return pos_ == s_.size();
  }

 private:
  void skip() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\r')) ++pos_;
  }
  bool boundary(const char* p) const {
    return p == s_.data() + s_.size() || *p == ' ' || *p == '\t' || *p == '\r';
  }
  std::string_view s_;
  std::size_t pos_ = 0;
};

bool is_blank(std::string_view line) {
  for (char c : line)
    if (c != ' ' && c != '\t' && c != '\r') return false;
  return true;
}

struct Line {
  std::string_view text;
  int number = 0;           // 1-based
  bool terminated = false;  // ends with '\n'
};

std::vector<Line> split_lines(std::string_view all) {
  std::vector<Line> lines;
  std::size_t start = 0;
  int n = 0;
  while (start < all.size()) {
    const std::size_t nl = all.find('\n', start);
    ++n;
    if (nl == std::string_view::npos) {
      lines.push_back({all.substr(start), n, false});
      break;
    }
    lines.push_back({all.substr(start, nl - start), n, true});
    start = nl + 1;
  }
  return lines;
}

}  // namespace

CdFrame cd_frame_at(const Pose2D& robot, const mapping::GridGeometry& geometry) {
  const mapping::CellIndex c = geometry.cell_of({robot.x_mm, robot.y_mm});
  CdFrame f;
  f.robot_x = c.x;
  f.robot_y = c.y;
  f.robot_theta_deg = whole_degrees(robot.theta_rad);
  return f;
}

CdFrame make_cd_frame(const Pose2D& robot, std::span<const mapping::WorldSegment> segments,
                      const mapping::FrameCells& cells, const mapping::OccupancyGrid* overlay,
                      const mapping::GridGeometry& geometry) {
  CdFrame f = cd_frame_at(robot, geometry);
  const std::size_t n = std::min(segments.size(), cells.segment_count());
  for (std::size_t k = 0; k < n; ++k) {
    const auto seg = cells.segment(k);
    if (seg.empty()) continue;  // outside the raster window: nothing to record
    CdObject o;
    o.object = static_cast<int>(f.objects.size()) + 1;
    o.distance_mm = round_to_int(segments[k].range_mm);
    o.cells.reserve(seg.size());
    for (mapping::CellIndex c : seg) {
      o.cells.push_back({c.x, c.y, overlay ? overlay->probability(c).value_or(0.5) : 1.0});
    }
    f.objects.push_back(std::move(o));
  }
  return f;
}

std::string format_cd_frame(const CdFrame& f, const std::vector<mapping::CellIndex>* misses) {
  std::string out;
  auto pose = [&](long object, long distance) {
    append_int(out, f.robot_x);
    out += ' ';
    append_int(out, f.robot_y);
    out += ' ';
    append_int(out, f.robot_theta_deg);
    out += ' ';
    append_int(out, object);
    out += ' ';
    append_int(out, distance);
    out += '\n';
  };
  if (f.objects.empty()) {
    pose(-1, -1);
    out += '\n';
  }
  for (const CdObject& o : f.objects) {
    pose(o.object, o.distance_mm);
    for (const CdCell& c : o.cells) {
      append_int(out, c.x);
      out += ' ';
      append_int(out, c.y);
      out += ' ';
      append_probability(out, c.probability);
      out += ';';
    }
    out += "\n\n";
  }
  if (misses != nullptr) out += format_cd_free_line(*misses);
  return out;
}

std::string format_cd_free_line(std::span<const mapping::CellIndex> misses) {
  std::vector<mapping::CellIndex> cells(misses.begin(), misses.end());
  std::sort(cells.begin(), cells.end(), [](mapping::CellIndex a, mapping::CellIndex b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  std::string out(kFreeTag);
  std::size_t i = 0;
  for (bool first_row = true; i < cells.size(); first_row = false) {
    const int y = cells[i].y;
    out += first_row ? ' ' : ';';
    append_int(out, y);
    while (i < cells.size() && cells[i].y == y) {
      const int x0 = cells[i].x;
      int last = x0;
      // A repeated cell joins its run: the line holds each cell once.
      for (++i; i < cells.size() && cells[i].y == y && cells[i].x <= last + 1; ++i) {
        last = cells[i].x;
      }
      out += ' ';
      append_int(out, x0);
      out += ' ';
      append_int(out, static_cast<long>(last) - x0 + 1);
    }
  }
  out += '\n';
  return out;
}

Expected<std::vector<mapping::CellIndex>> parse_cd_free_line(std::string_view line) {
  auto error = [](const std::string& what) { return Status::error("#free line: " + what); };
  if (!line.starts_with(kFreeTag)) return error("does not start with '#free'");
  std::string_view rest = line.substr(kFreeTag.size());
  if (!rest.empty() && rest[0] != ' ' && rest[0] != '\t' && rest[0] != '\r') {
    return error("'#free' must be followed by a blank");
  }
  std::vector<mapping::CellIndex> cells;
  long last_y = std::numeric_limits<long>::min();
  for (int row = 1; !rest.empty(); ++row) {
    const std::size_t semi = rest.find(';');
    const std::string_view entry = rest.substr(0, semi);
    rest = semi == std::string_view::npos ? std::string_view{} : rest.substr(semi + 1);
    if (is_blank(entry)) continue;
    const std::string where = "row " + std::to_string(row) + ": ";
    Fields f(entry);
    long y = 0;
    if (!f.next_int(y)) return error(where + "expected 'y x0 n ...' (integers)");
    if (!in_cell_range(y)) return error(where + "cell y is out of range");
    if (y <= last_y) return error(where + "rows must be in ascending y, each once");
    last_y = y;
    long end = std::numeric_limits<long>::min();  // one past the last run's last cell
    int runs = 0;
    while (!f.at_end()) {
      long x0 = 0, n = 0;
      if (!f.next_int(x0) || !f.next_int(n)) return error(where + "expected 'x0 n' pairs (integers)");
      if (n < 1 || n > 2L * mapping::kMaxCellIndex + 1) {
        return error(where + "a run's length must be in [1, " +
                     std::to_string(2L * mapping::kMaxCellIndex + 1) + "]");
      }
      if (!in_cell_range(x0) || x0 + n - 1 > mapping::kMaxCellIndex) {
        return error(where + "cell x is out of range");
      }
      if (end != std::numeric_limits<long>::min() && x0 <= end) {
        return error(where + "runs must ascend without touching");
      }
      if (cells.size() + static_cast<std::size_t>(n) > kMaxFreeCells) {
        return error("more than " + std::to_string(kMaxFreeCells) + " cells");
      }
      for (long x = x0; x < x0 + n; ++x) {
        cells.push_back({static_cast<int>(x), static_cast<int>(y)});
      }
      end = x0 + n;
      ++runs;
    }
    if (runs == 0) return error(where + "a row needs at least one 'x0 n' run");
  }
  return cells;
}

std::string cd_header_line(double resolution_mm) {
  std::string header(kMagic);
  header += "1 resolution_mm=";
  // Integral resolutions (the usual case) print as integers; others keep their decimals so a
  // reader can rebuild world positions.
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, resolution_mm);
  header.append(buf, r.ptr);
  header += " units: robot x y in cells, theta in whole degrees 0-359, distance in mm\n";
  return header;
}

Expected<PlaneDataWriter> PlaneDataWriter::append_to(const fs::path& path, std::size_t frames) {
  PlaneDataWriter w;
  w.path_ = path;
  w.file_.reset(std::fopen(path.c_str(), "ab"));
  if (!w.file_) {
    return Status::error(path.string() + ": cannot open for appending: " + std::strerror(errno));
  }
  w.frames_ = frames;
  return w;
}

Expected<PlaneDataWriter> PlaneDataWriter::create(const fs::path& path, double resolution_mm) {
  if (!(resolution_mm >= 10 && resolution_mm <= 1000)) {
    return Status::error(path.string() + ": resolution_mm must be in [10, 1000]");
  }
  PlaneDataWriter w;
  w.path_ = path;
  w.file_.reset(std::fopen(path.c_str(), "wb"));
  if (!w.file_) {
    return Status::error(path.string() + ": cannot open for writing: " + std::strerror(errno));
  }
  const std::string header = cd_header_line(resolution_mm);
  if (std::fwrite(header.data(), 1, header.size(), w.file_.get()) != header.size() ||
      std::fflush(w.file_.get()) != 0) {
    return Status::error(path.string() + ": write failed: " + std::strerror(errno));
  }
  return w;
}

Status PlaneDataWriter::write(const CdFrame& frame,
                              const std::vector<mapping::CellIndex>* misses) {
  if (!file_) return Status::error(path_.string() + ": writer is closed");
  if (failed_) return Status::error(path_.string() + ": an earlier write failed");
  const std::string text = format_cd_frame(frame, misses);
  // Records hold no '#': the #free line, when there is one, starts at the first.
  const std::size_t records = std::min(text.find('#'), text.size());
  // One fwrite and a flush per frame: a kill between frames loses nothing, a kill inside one
  // leaves at most one incomplete record, which the reader drops and reports.
  if (std::fwrite(text.data(), 1, text.size(), file_.get()) != text.size() ||
      std::fflush(file_.get()) != 0) {
    failed_ = true;
    return Status::error(path_.string() + ": write failed: " + std::strerror(errno));
  }
  ++frames_;
  record_bytes_ += records;
  free_line_bytes_ += text.size() - records;
  return Status::ok();
}

Status PlaneDataWriter::sync() {
  if (!file_) return Status::error(path_.string() + ": writer is closed");
  if (failed_) return Status::error(path_.string() + ": an earlier write failed");
  if (std::fflush(file_.get()) != 0 || ::fsync(::fileno(file_.get())) != 0) {
    failed_ = true;
    const int error = errno;
    return Status::error(path_.string() + ": sync to disk failed: " + std::strerror(error) +
                         (error == ENOSPC ? " (disk full)" : ""));
  }
  return Status::ok();
}

Status PlaneDataWriter::close() {
  if (!file_) return Status::ok();
  const bool ok = std::fflush(file_.get()) == 0 && ::fsync(::fileno(file_.get())) == 0;
  const int error = errno;
  std::FILE* f = file_.release();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    return Status::error(path_.string() + ": close failed: " + std::strerror(ok ? errno : error));
  }
  return Status::ok();
}

Expected<CdFile> read_plane_data(const fs::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return bytes.status();
  return parse_plane_data(*bytes, path.string());
}

Expected<CdFile> parse_plane_data(std::string_view bytes, const std::string& name) {
  const std::vector<Line> lines = split_lines(bytes);
  auto at = [&](const Line& l, const std::string& what) {
    return Status::error(name + ":" + std::to_string(l.number) + ": " + what);
  };
  CdFile file;
  if (lines.empty() || lines[0].text.substr(0, kMagic.size()) != kMagic) {
    return Status::error(name + ":1: not a stereomap .cd file (no '# stereomap-cd 1' header)");
  }
  {
    Fields h(lines[0].text.substr(kMagic.size()));
    long version = 0;
    if (!h.next_int(version) || version != 1) {
      return at(lines[0], "unsupported .cd version (this reader knows version 1)");
    }
    const std::string_view text = lines[0].text;
    const std::size_t r = text.find("resolution_mm=");
    if (r == std::string_view::npos) return at(lines[0], "header has no resolution_mm=");
    const char* p = text.data() + r + 14;
    double res = 0;
    const auto fc = std::from_chars(p, text.data() + text.size(), res);
    if (fc.ec != std::errc() || !(res >= 10 && res <= 1000)) {
      return at(lines[0], "resolution_mm must be a number in [10, 1000]");
    }
    file.resolution_mm = res;
  }

  std::size_t i = 1;
  auto truncate_at = [&](const Line& l) {
    file.truncated = true;
    file.truncation = name + ":" + std::to_string(l.number) +
                      ": last record is incomplete (dropped)";
  };
  while (i < lines.size()) {
    const Line& pose_line = lines[i];
    if (pose_line.text.starts_with('#') || (is_blank(pose_line.text) && pose_line.terminated)) {
      ++i;
      continue;
    }
    if (!pose_line.terminated) {
      truncate_at(pose_line);
      break;
    }
    Fields f(pose_line.text);
    long rx, ry, th, obj, dist;
    if (!f.next_int(rx) || !f.next_int(ry) || !f.next_int(th) || !f.next_int(obj) ||
        !f.next_int(dist) || !f.at_end()) {
      return at(pose_line,
                "expected 'robot.x robot.y robot.theta object# distance_mm' (5 integers)");
    }
    if (th < 0 || th > 359) return at(pose_line, "robot.theta must be in 0..359");
    if (obj == 0 || obj < -1) return at(pose_line, "object# must be -1 or 1, 2, ...");
    if (!in_cell_range(rx) || !in_cell_range(ry)) {
      return at(pose_line, "robot cell is out of range");
    }
    // The record's remaining lines: a blank line for -1, else a cells line and a blank line.
    const std::size_t need = obj == -1 ? 1 : 2;
    if (i + need >= lines.size()) {
      // Not all of its lines are there: the end of the file cut the record short.
      truncate_at(pose_line);
      break;
    }
    std::vector<CdCell> cells;
    if (obj != -1) {
      const Line& cl = lines[i + 1];
      if (!cl.terminated) {
        truncate_at(pose_line);
        break;
      }
      std::string_view rest = cl.text;
      while (!rest.empty()) {
        const std::size_t semi = rest.find(';');
        const std::string_view entry = rest.substr(0, semi);
        rest = semi == std::string_view::npos ? std::string_view{} : rest.substr(semi + 1);
        if (is_blank(entry)) continue;
        Fields e(entry);
        long cx, cy;
        double p;
        if (!e.next_int(cx) || !e.next_int(cy) || !e.next_double(p) || !e.at_end()) {
          return at(cl, "expected 'cell.x cell.y probability;' entries");
        }
        if (!(p >= 0 && p <= 1)) return at(cl, "probability must be in [0, 1]");
        if (!in_cell_range(cx) || !in_cell_range(cy)) {
          return at(cl, "cell index is out of range");
        }
        cells.push_back({static_cast<int>(cx), static_cast<int>(cy), p});
      }
    } else if (dist != -1) {
      return at(pose_line, "a record with object# -1 must have distance -1");
    }
    const Line& blank = lines[i + need];
    if (!blank.terminated) {
      truncate_at(pose_line);
      break;
    }
    if (!is_blank(blank.text)) {
      return at(blank, obj == -1 ? "expected a blank line after an object# -1 record"
                                 : "expected a blank line after the cells line");
    }
    // Group records into frames: -1 and 1 start a frame, k > 1 continues it.
    if (obj == -1 || obj == 1) {
      CdFrame frame;
      frame.robot_x = static_cast<int>(rx);
      frame.robot_y = static_cast<int>(ry);
      frame.robot_theta_deg = static_cast<int>(th);
      file.frames.push_back(std::move(frame));
    } else {
      if (file.frames.empty() || file.frames.back().objects.empty() ||
          file.frames.back().objects.back().object != obj - 1) {
        return at(pose_line, "object# " + std::to_string(obj) +
                                 " does not follow object# " + std::to_string(obj - 1) +
                                 " of the same frame");
      }
      const CdFrame& cur = file.frames.back();
      if (cur.robot_x != rx || cur.robot_y != ry || cur.robot_theta_deg != th) {
        return at(pose_line, "robot pose differs from the frame's object# 1");
      }
    }
    if (obj != -1) {
      CdObject o;
      o.object = static_cast<int>(obj);
      o.distance_mm = static_cast<int>(std::clamp<long>(dist, std::numeric_limits<int>::min(),
                                                        std::numeric_limits<int>::max()));
      o.cells = std::move(cells);
      file.frames.back().objects.push_back(std::move(o));
    }
    i += need + 1;
  }
  return file;
}

}  // namespace stereomap::io
