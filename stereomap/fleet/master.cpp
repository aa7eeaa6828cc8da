#include "stereomap/fleet/master.h"

#include <mosquitto.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <future>
#include <limits>
#include <thread>

#include "stereomap/core/field_text.h"
#include "stereomap/core/files.h"
#include "stereomap/core/number_text.h"
#include "stereomap/io/csv.h"
#include "stereomap/io/map_export.h"
#include "stereomap/io/ros_map.h"

namespace stereomap::fleet {

namespace fs = std::filesystem;

namespace {

// At most this many notes about dropped messages are printed; the rest are only counted
// (master.json), so that a robot sending rubbish cannot flood the terminal.
constexpr long kMaxDropNotes = 20;

// Appends one `first,last` line to gaps.csv and flushes it, before the frame after the gap is
// written: a restart then counts the gap and expects the right sequence number.
Status append_gap(RobotRecord& r, const fs::path& path, std::int64_t first, std::int64_t last) {
  if (r.gaps_file == nullptr) {
    r.gaps_file = std::fopen(path.c_str(), "ab");
    if (r.gaps_file == nullptr) {
      return Status::error(path.string() + ": cannot open for appending: " + std::strerror(errno));
    }
  }
  const std::string line = std::to_string(first) + "," + std::to_string(last) + "\n";
  if (std::fwrite(line.data(), 1, line.size(), r.gaps_file) != line.size() ||
      std::fflush(r.gaps_file) != 0) {
    return Status::error(path.string() + ": write failed: " + std::strerror(errno));
  }
  return Status::ok();
}

// gaps.csv back (CSV rules of docs/formats.md#csv-files, no header): the number of frames its
// gaps skipped. A torn last line (a kill inside the write) is not counted, as the frame after
// that gap was never written either; `torn_line` gets its number (0: none).
Expected<long> read_gaps(const fs::path& path, long& gaps, int& torn_line) {
  torn_line = 0;
  std::error_code ec;
  if (!fs::exists(path, ec)) return 0L;
  auto csv = io::CsvFile::read(path, {io::CsvHeader::kNone});
  if (!csv) return csv.status();
  long missing = 0;
  for (const io::CsvRecord& r : csv->records()) {
    if (r.unterminated) {
      torn_line = r.line;
      break;
    }
    STEREOMAP_RETURN_IF_ERROR(csv->check_field_count(r, 2, "first,last"));
    std::int64_t first = 0, last = 0;
    if (!parse_integer(r.fields[0], first) || first < 0) {
      return csv->field_error(r, 0, "first", "must be a sequence number >= 0");
    }
    if (!parse_integer(r.fields[1], last) || last < first) {
      return csv->field_error(r, 1, "last", "must be a sequence number >= first");
    }
    if (last - first >= std::numeric_limits<long>::max() - missing) {
      return csv->error(r.line, "the gaps add up to more frames than a long counts");
    }
    missing += static_cast<long>(last - first + 1);
    ++gaps;
  }
  return missing;
}

}  // namespace

FleetMap::FleetMap(FleetMap&& o) noexcept { *this = std::move(o); }

FleetMap& FleetMap::operator=(FleetMap&& o) noexcept {
  if (this == &o) return *this;
  for (auto& [id, r] : robots_) {
    if (r.gaps_file) std::fclose(r.gaps_file);
  }
  options_ = std::move(o.options_);
  geometry_ = o.geometry_;
  detections_ = std::move(o.detections_);
  robots_ = std::move(o.robots_);
  o.robots_.clear();
  latency_ms_ = std::move(o.latency_ms_);
  malformed_ = o.malformed_;
  frames_ = o.frames_;
  messages_ = o.messages_;
  dirty_ = o.dirty_;
  return *this;
}

FleetMap::~FleetMap() {
  for (auto& [id, r] : robots_) {
    if (r.gaps_file) std::fclose(r.gaps_file);
  }
}

Expected<FleetMap> FleetMap::open(const FleetMapOptions& options) {
  if (options.max_payload_bytes < 1 || options.max_payload_bytes > (std::size_t{256} << 20)) {
    return Status::error("max_payload_bytes = " + std::to_string(options.max_payload_bytes) +
                         ": must be in [1, 268435456]");
  }
  FleetMap m;
  m.options_ = options;
  m.geometry_ = mapping::GridGeometry{options.resolution_mm};
  auto det = mapping::DetectionGrid::create(m.geometry_);
  if (!det) return det.status();
  m.detections_.emplace(std::move(*det));
  std::error_code ec;
  fs::create_directories(options.outdir / "robots", ec);
  if (ec) {
    return Status::error((options.outdir / "robots").string() + ": cannot create: " + ec.message());
  }
  STEREOMAP_RETURN_IF_ERROR(m.recover());
  return m;
}

void FleetMap::note(const std::string& line) {
  if (options_.on_note) options_.on_note(line);
}

void FleetMap::drop(const std::string& line) {
  ++malformed_;
  if (malformed_ <= kMaxDropNotes) {
    note(line + " (dropped" + (malformed_ == kMaxDropNotes ? "; further drops are only counted"
                                                           : "") + ")");
  }
}

// A master that was stopped or killed left robots/ID/{map.cd, gaps.csv, info.json}: read them
// back, so that the next frame of each robot is the one after its last written, and replay the
// frames into the map.
Status FleetMap::recover() {
  std::error_code ec;
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(options_.outdir / "robots", ec)) {
    if (e.is_directory(ec)) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& dir : dirs) {
    const std::string id = dir.filename().string();
    if (!validate_robot_id(id)) continue;  // not ours
    RobotRecord& r = robots_[id];
    if (fs::exists(dir / "info.json", ec)) {
      auto bytes = read_file(dir / "info.json");
      if (!bytes) return bytes.status();
      auto info = decode_info(*bytes, (dir / "info.json").string());
      if (!info) return info.status();
      r.info = std::move(*info);
      r.info_written = true;
    }
    const fs::path cd_path = dir / "map.cd";
    if (fs::exists(cd_path, ec)) {
      auto cd = io::read_plane_data(cd_path);
      if (!cd) return cd.status();
      if (cd->resolution_mm != options_.resolution_mm) {
        return Status::error(cd_path.string() + ": resolution_mm " + std::to_string(cd->resolution_mm) +
                             " is not the master's " + std::to_string(options_.resolution_mm));
      }
      if (cd->truncated) {
        // A kill inside a write: keep the whole frames, atomically, and say so.
        std::string text = io::cd_header_line(cd->resolution_mm);
        for (const io::CdFrame& f : cd->frames) text += io::format_cd_frame(f);
        STEREOMAP_RETURN_IF_ERROR(write_file_atomically(cd_path, text));
        note(cd->truncation);
      }
      auto w = io::PlaneDataWriter::append_to(cd_path, cd->frames.size());
      if (!w) return w.status();
      r.cd.emplace(std::move(*w));
      r.frames = static_cast<long>(cd->frames.size());
      for (const io::CdFrame& f : cd->frames) place(r, f);
    }
    const fs::path gaps_path = dir / "gaps.csv";
    int torn_line = 0;
    auto missing = read_gaps(gaps_path, r.gaps, torn_line);
    if (!missing) return missing.status();
    if (torn_line > 0) {
      // The next gap is appended to this file: the torn line goes first, atomically, or the
      // two would run together into one bad line ("5," then "7,9": "5,7,9").
      auto bytes = read_file(gaps_path);
      if (!bytes) return bytes.status();
      STEREOMAP_RETURN_IF_ERROR(
          write_file_atomically(gaps_path, bytes->substr(0, bytes->rfind('\n') + 1)));
      note(gaps_path.string() + ":" + std::to_string(torn_line) +
           ": last line is cut short; dropped");
    }
    r.missing = *missing;
    r.next_seq = r.frames + r.missing;
    frames_ += r.frames;
  }
  if (options_.on_robot) {
    for (const auto& [id, r] : robots_) options_.on_robot(id, r, nullptr);
  }
  if (!robots_.empty()) {
    note("read back " + std::to_string(robots_.size()) + " robots, " + std::to_string(frames_) +
         " frames from " + options_.outdir.string());
  }
  return Status::ok();
}

Expected<RobotRecord*> FleetMap::robot(const std::string& id) {
  auto [it, inserted] = robots_.try_emplace(id);
  RobotRecord& r = it->second;
  if (!r.cd) {
    const fs::path dir = options_.outdir / "robots" / id;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return Status::error(dir.string() + ": cannot create: " + ec.message());
    auto w = io::PlaneDataWriter::create(dir / "map.cd", options_.resolution_mm);
    if (!w) return w.status();
    r.cd.emplace(std::move(*w));
    if (inserted) note("robot " + id + " joined");
  }
  return &r;
}

// Cells go into the master map in the fleet frame; until the robot's info (its fleet pose) has
// come, its frames wait.
void FleetMap::place(RobotRecord& r, const io::CdFrame& frame) {
  if (!r.info) {
    r.unplaced.push_back(frame);
    return;
  }
  const Pose2D& pose = r.info->fleet_pose;
  r.path_mm.push_back(pose.apply(geometry_.centre_of({frame.robot_x, frame.robot_y})));
  for (const io::CdObject& o : frame.objects) {
    for (const io::CdCell& c : o.cells) {
      const mapping::CellIndex cell = to_fleet_cell({c.x, c.y}, pose, geometry_);
      const std::uint32_t n = detections_->hits(cell);
      if (n != UINT32_MAX) detections_->set_hits(cell, n + 1);
    }
  }
  dirty_ = true;
}

Status FleetMap::on_message(std::string_view topic, std::string_view payload,
                            std::int64_t received_us) {
  ++messages_;
  const std::string name = field_text(topic, 120);
  // Refused before it is parsed: a robot (or anyone with the broker's password) sending
  // megabytes must not cost the message thread the time to read them.
  if (payload.size() > options_.max_payload_bytes) {
    drop(name + ": a payload of " + std::to_string(payload.size()) + " bytes is over the limit of " +
         std::to_string(options_.max_payload_bytes));
    return Status::ok();
  }
  const TopicParts parts = parse_topic(topic);
  switch (parts.kind) {
    case TopicParts::Kind::kFrames:
      return on_frame(parts.robot_id, name, payload, received_us);
    case TopicParts::Kind::kInfo:
      return on_info(parts.robot_id, name, payload);
    case TopicParts::Kind::kOther:
      drop(name + ": not a stereomap robot topic");
      return Status::ok();
  }
  return Status::ok();
}

Status FleetMap::on_frame(const std::string& id, const std::string& topic,
                          std::string_view payload, std::int64_t received_us) {
  auto m = decode_frame(payload, topic);
  if (!m) {
    drop(m.status().message());
    return Status::ok();
  }
  if (m->resolution_mm != options_.resolution_mm) {
    drop(topic + ": resolution_mm " + exact_number_text(m->resolution_mm) +
         " is not the master's " + exact_number_text(options_.resolution_mm));
    return Status::ok();
  }
  if (m->sent_us > 0) latency_ms_.add(static_cast<double>(received_us - m->sent_us) / 1000.0);
  auto r = robot(id);
  if (!r) return r.status();
  RobotRecord& rec = **r;
  if (m->seq < rec.next_seq) {
    ++rec.duplicates;  // QoS 1 redelivers: at least once, so duplicates are expected
    return Status::ok();
  }
  if (m->seq > rec.next_seq) {
    const fs::path gaps = options_.outdir / "robots" / id / "gaps.csv";
    STEREOMAP_RETURN_IF_ERROR(append_gap(rec, gaps, rec.next_seq, m->seq - 1));
    note("robot " + id + ": frames " + std::to_string(rec.next_seq) + ".." +
         std::to_string(m->seq - 1) + " missing (gaps.csv)");
    rec.missing += m->seq - rec.next_seq;
    ++rec.gaps;
  }
  STEREOMAP_RETURN_IF_ERROR(rec.cd->write(m->frame));
  rec.next_seq = m->seq + 1;
  ++rec.frames;
  ++frames_;
  place(rec, m->frame);
  if (options_.on_robot) options_.on_robot(id, rec, &m->frame);
  return Status::ok();
}

Status FleetMap::on_info(const std::string& id, const std::string& topic,
                         std::string_view payload) {
  auto info = decode_info(payload, topic);
  if (!info) {
    drop(info.status().message());
    return Status::ok();
  }
  if (info->robot_id != id) {
    drop(topic + ": robot_id '" + info->robot_id + "' is not the topic's");
    return Status::ok();
  }
  if (info->resolution_mm != options_.resolution_mm) {
    drop(topic + ": resolution_mm " + exact_number_text(info->resolution_mm) +
         " is not the master's " + exact_number_text(options_.resolution_mm));
    return Status::ok();
  }
  auto rec = robot(id);
  if (!rec) return rec.status();
  RobotRecord& r = **rec;
  if (r.info) {
    // The first description holds for the folder, so that a restart replays the same map.
    const Pose2D& a = r.info->fleet_pose;
    const Pose2D& b = info->fleet_pose;
    if (a.x_mm != b.x_mm || a.y_mm != b.y_mm || a.theta_rad != b.theta_rad) {
      note("robot " + id + ": a new fleet pose in its info is ignored (the first holds)");
    }
    return Status::ok();
  }
  // info.json is written at the next checkpoint, off this thread: a hundred robots joining at
  // once would otherwise stall the messages behind two fsync()s each. Until then a restart gets
  // the description again from the broker, which retains it.
  r.info_payload = std::string(payload);
  r.info = std::move(*info);
  std::vector<io::CdFrame> waiting;
  waiting.swap(r.unplaced);
  for (const io::CdFrame& f : waiting) place(r, f);
  dirty_ = true;
  if (options_.on_robot) options_.on_robot(id, r, nullptr);
  return Status::ok();
}

nlohmann::json FleetMap::stats_json() const {
  nlohmann::json j;
  j["resolution_mm"] = options_.resolution_mm;
  j["messages"] = messages_;
  j["frames"] = frames_;
  j["malformed"] = malformed_;
  long dup = 0, missing = 0;
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& [id, r] : robots_) {
    robots[id] = {{"frames", r.frames},        {"next_seq", r.next_seq},
                  {"duplicates", r.duplicates}, {"missing", r.missing},
                  {"gaps", r.gaps},            {"info", r.info.has_value()},
                  {"unplaced", r.unplaced.size()}};
    dup += r.duplicates;
    missing += r.missing;
  }
  j["duplicates"] = dup;
  j["missing"] = missing;
  j["robots"] = robots;
  j["latency_ms"] = {{"count", latency_ms_.count()},
                     {"p50", latency_ms_.percentile(50)},
                     {"p99", latency_ms_.percentile(99)},
                     {"max", latency_ms_.max()}};
  return j;
}

FleetCheckpoint FleetMap::snapshot() {
  FleetCheckpoint c;
  c.outdir = options_.outdir;
  c.detections = detections_;
  for (auto& [id, r] : robots_) {
    if (!r.path_mm.empty()) c.paths_mm.push_back(r.path_mm);
    if (r.cd && !r.cd->closed()) c.cd_paths.push_back(r.cd->path());
    if (r.info && !r.info_written) {
      c.infos.emplace_back(options_.outdir / "robots" / id / "info.json", r.info_payload + "\n");
      r.info_written = true;
    }
  }
  c.stats = stats_json();
  dirty_ = false;
  return c;
}

Status write_checkpoint(const FleetCheckpoint& c) {
  // The robots' streams first: no map on disk shows frames their map.cd could lose. Any
  // descriptor of a file syncs its data, so the writer's own FILE is not needed here.
  for (const fs::path& cd : c.cd_paths) STEREOMAP_RETURN_IF_ERROR(sync_path(cd, cd));
  for (const auto& [path, text] : c.infos) STEREOMAP_RETURN_IF_ERROR(write_file_atomically(path, text));
  const fs::path& out = c.outdir;
  const mapping::DetectionGrid& det = *c.detections;
  const mapping::GridGeometry& geometry = det.geometry();
  mapping::CellBox box = det.bounds();
  for (const auto& path : c.paths_mm) {
    for (const Point2& p : path) box.extend(geometry.cell_of(p));
  }
  if (!box.empty()) {
    STEREOMAP_RETURN_IF_ERROR(
        mapping::check_map_span(box, mapping::kExportBytesPerCell, (out / "map.pgm").string()));
    // .cd records carry the cells each frame hit, not the free space it saw: the master map is
    // the fleet's detections, as `run` writes map.pgm without an overlay.
    const io::RosMap map = io::detections_to_ros_map(det, box);
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out / "map", map));
    STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out / "detections", map));
    io::MapPicture picture;
    picture.detections = &det;
    picture.robot_paths = c.paths_mm;
    STEREOMAP_RETURN_IF_ERROR(io::write_map_png(out / "map.png", picture, geometry.resolution_mm));
  }
  return write_file_atomically(out / "master.json", c.stats.dump(2) + "\n");
}

Status FleetMap::checkpoint() { return write_checkpoint(snapshot()); }

Status FleetMap::close() {
  STEREOMAP_RETURN_IF_ERROR(checkpoint());
  for (auto& [id, r] : robots_) {
    if (r.cd) STEREOMAP_RETURN_IF_ERROR(r.cd->close());
    if (r.gaps_file) {
      std::fclose(r.gaps_file);
      r.gaps_file = nullptr;
    }
  }
  return Status::ok();
}

namespace {

struct MasterContext {
  FleetMap* map = nullptr;
  const MasterOptions* options = nullptr;
  Status failure;           // the master's own files could not be written
  int refused = -1;         // the broker's CONNACK code when it refused us
  bool connected = false;
  int subscriptions = 0;    // acknowledged in this connection
};

extern "C" void master_on_connect(struct mosquitto* m, void* obj, int rc) {
  auto* ctx = static_cast<MasterContext*>(obj);
  if (rc != 0) {
    ctx->refused = rc;
    return;
  }
  ctx->connected = true;
  ctx->subscriptions = 0;
  // The session is persistent, so the broker keeps the subscriptions; subscribing again on
  // every connection costs nothing and covers a broker that lost its state.
  mosquitto_subscribe(m, nullptr, kFramesFilter, 1);
  mosquitto_subscribe(m, nullptr, kInfoFilter, 1);
}

extern "C" void master_on_subscribe(struct mosquitto*, void* obj, int, int count,
                                    const int* granted) {
  auto* ctx = static_cast<MasterContext*>(obj);
  for (int i = 0; i < count; ++i) {
    if (granted[i] > 2) {
      ctx->failure = Status::error("the broker refused the subscription (its ACL?)");
      return;
    }
  }
  if (++ctx->subscriptions == 2 && ctx->options->map.on_note) {
    ctx->options->map.on_note(std::string("subscribed to ") + kFramesFilter + " and " + kInfoFilter);
  }
}

extern "C" void master_on_disconnect(struct mosquitto*, void* obj, int) {
  static_cast<MasterContext*>(obj)->connected = false;
}

// Runs on the thread that calls mosquitto_loop (ours), before libmosquitto sends the PUBACK:
// a frame the broker has seen acknowledged is already in robots/ID/map.cd (flushed).
extern "C" void master_on_message(struct mosquitto*, void* obj, const struct mosquitto_message* msg) {
  auto* ctx = static_cast<MasterContext*>(obj);
  if (!ctx->failure.is_ok()) return;
  const std::string_view payload(static_cast<const char*>(msg->payload),
                                 static_cast<std::size_t>(std::max(0, msg->payloadlen)));
  Status st = ctx->map->on_message(msg->topic ? msg->topic : "", payload, now_us());
  if (!st) ctx->failure = std::move(st);
}

}  // namespace

Status run_master(const MasterOptions& options, const std::atomic<bool>& stop) {
  auto map = FleetMap::open(options.map);
  if (!map) return map.status();
  ClientOptions client = options.client;
  if (client.client_id.empty()) client.client_id = "stereomap-master";
  client.clean_session = false;
  MasterContext ctx;
  ctx.map = &*map;
  ctx.options = &options;
  auto m = make_client(client, &ctx);
  if (!m) return m.status();
  mosquitto_connect_callback_set(m->get(), master_on_connect);
  mosquitto_disconnect_callback_set(m->get(), master_on_disconnect);
  mosquitto_message_callback_set(m->get(), master_on_message);
  mosquitto_subscribe_callback_set(m->get(), master_on_subscribe);
  const std::string where = "--broker mqtt://" + broker_text(client.broker);
  int rc = mosquitto_connect(m->get(), client.broker.host.c_str(), client.broker.port,
                             client.keepalive_s);
  if (rc != MOSQ_ERR_SUCCESS) return Status::error(where + ": cannot connect: " + mqtt_error_text(rc));

  using Clock = std::chrono::steady_clock;
  auto last_checkpoint = Clock::now();
  std::future<Status> writing;
  bool link_lost_noted = false;
  while (!stop.load()) {
    rc = mosquitto_loop(m->get(), 100, 1);
    if (ctx.refused >= 0) {
      return Status::error(where + ": the broker refused the connection: " +
                           mosquitto_connack_string(ctx.refused));
    }
    if (!ctx.failure) break;
    if (rc != MOSQ_ERR_SUCCESS) {
      if (!link_lost_noted && options.map.on_note) {
        options.map.on_note(where + ": link lost (" + mqtt_error_text(rc) + "); reconnecting");
      }
      link_lost_noted = true;
      for (int i = 0; i < 10 && !stop.load(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      if (mosquitto_reconnect(m->get()) == MOSQ_ERR_SUCCESS) link_lost_noted = false;
    }
    // One checkpoint at a time, written on its own thread while messages go on.
    if (writing.valid() && writing.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      Status st = writing.get();
      if (!st) {
        ctx.failure = std::move(st);
        break;
      }
    }
    if (!writing.valid() && map->dirty() &&
        Clock::now() - last_checkpoint >= std::chrono::milliseconds(options.checkpoint_ms)) {
      writing = std::async(std::launch::async, [c = map->snapshot(), &options] {
        Status st = write_checkpoint(c);
        if (st && options.on_checkpoint) options.on_checkpoint();
        return st;
      });
      last_checkpoint = Clock::now();
    }
  }
  mosquitto_disconnect(m->get());
  if (writing.valid()) {
    Status st = writing.get();
    if (!st && ctx.failure) ctx.failure = std::move(st);
  }
  if (!ctx.failure) {
    (void)map->close();
    return ctx.failure;
  }
  Status closed = map->close();
  if (closed && options.on_checkpoint) options.on_checkpoint();
  return closed;
}

}  // namespace stereomap::fleet
