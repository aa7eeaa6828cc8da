#pragma once
// The master's side of the fleet (docs/fleet.md). FleetMap takes messages as they come (topic,
// payload) and keeps the master folder: robots/ID/map.cd (each robot's frames in sequence order,
// each once; duplicates dropped, gaps written to robots/ID/gaps.csv), robots/ID/info.json, and
// the master map in the fleet frame (map.pgm/.yaml, detections.pgm/.yaml, map.png with every
// robot's path, master.json), rewritten atomically at checkpoints. A master that restarts on
// the same folder reads it back and goes on where it stopped. No network code in FleetMap:
// run_master() connects it to a broker.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "stereomap/core/histogram.h"
#include "stereomap/core/status.h"
#include "stereomap/fleet/client.h"
#include "stereomap/fleet/messages.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/mapping/occupancy.h"

namespace stereomap::fleet {

struct RobotRecord;

/// The largest message payload the master reads (docs/fleet.md, "The payload limit"): the
/// simulated runs' frames are 160 – 690 bytes on average, 2 331 at most; a frame of 89 objects
/// crossing the whole rasteriser window at the widest cell indices still fits. Bigger payloads
/// are refused unparsed, as malformed.
inline constexpr std::size_t kMaxPayloadBytes = std::size_t{1} << 20;

struct FleetMapOptions {
  std::filesystem::path outdir;
  double resolution_mm = 100.0;  ///< the master map's cell; every robot's must be the same
  /// Payloads longer than this are counted as malformed and dropped before they are parsed;
  /// bytes, [1, 256 MiB] (MQTT's own limit).
  std::size_t max_payload_bytes = kMaxPayloadBytes;
  /// Called with each note (a gap, a dropped message, a robot that joined): one line each.
  std::function<void(const std::string&)> on_note;
  /// Called on the message thread when a robot's record changed (`master --serve` follows the
  /// robots with it): after a frame was appended to robots/ID/map.cd and flushed (`frame` is
  /// that frame, `record.frames - 1` its index there), when its first description came, and
  /// once for each robot read back by open() (`frame` null in both). Must not call the FleetMap.
  std::function<void(const std::string& id, const RobotRecord& record,
                     const io::CdFrame* frame)> on_robot;
};

/// What a checkpoint writes, copied out of a FleetMap so that another thread can write it
/// while messages go on arriving (the map's files take tens of fsync()s).
struct FleetCheckpoint {
  std::filesystem::path outdir;
  std::optional<mapping::DetectionGrid> detections;
  std::vector<std::vector<Point2>> paths_mm;
  nlohmann::json stats;
  std::vector<std::filesystem::path> cd_paths;  ///< fsync()ed before the maps are written
  std::vector<std::pair<std::filesystem::path, std::string>> infos;  ///< info.json not yet written
};

/// Writes a checkpoint: the robots' map.cd fsync()ed, then info.json, the maps and master.json,
/// each atomically.
Status write_checkpoint(const FleetCheckpoint& checkpoint);

/// One robot as the master sees it.
struct RobotRecord {
  std::optional<RobotInfo> info;
  std::optional<io::PlaneDataWriter> cd;
  std::int64_t next_seq = 0;   ///< the sequence number expected next
  long frames = 0;             ///< frames in robots/ID/map.cd
  long duplicates = 0;         ///< dropped: a sequence number already written (or skipped)
  long missing = 0;            ///< frames in gaps
  long gaps = 0;
  std::vector<Point2> path_mm;       ///< fleet frame; placed frames only
  std::vector<io::CdFrame> unplaced; ///< frames that came before the robot's info
  std::string info_payload;          ///< as received, for info.json
  bool info_written = false;         ///< info.json is on disk (or is in a checkpoint being written)
  std::FILE* gaps_file = nullptr;
};

class FleetMap {
 public:
  /// Makes `outdir` (and robots/) or reads back what a previous master left there.
  [[nodiscard]] static Expected<FleetMap> open(const FleetMapOptions& options);
  FleetMap(FleetMap&&) noexcept;
  FleetMap& operator=(FleetMap&&) noexcept;
  ~FleetMap();

  /// One message; never throws, whatever the payload. A frame that does not parse, a topic
  /// that is not ours, a cell size not the master's: counted and dropped, with a note. Fails
  /// only when the master's own files cannot be written (a full disk).
  Status on_message(std::string_view topic, std::string_view payload, std::int64_t received_us);

  /// What a checkpoint would write now; marks the robots' info.json as written.
  FleetCheckpoint snapshot();
  /// write_checkpoint(snapshot()): every robot's map.cd fsync()ed, then the maps and master.json.
  Status checkpoint();
  /// The last checkpoint; closes the files.
  Status close();

  [[nodiscard]] bool dirty() const { return dirty_; }
  [[nodiscard]] const std::map<std::string, RobotRecord>& robots() const { return robots_; }
  [[nodiscard]] long malformed() const { return malformed_; }
  [[nodiscard]] long frames() const { return frames_; }
  /// master.json's content.
  [[nodiscard]] nlohmann::json stats_json() const;

 private:
  FleetMap() = default;
  Status recover();
  Expected<RobotRecord*> robot(const std::string& id);
  Status on_frame(const std::string& id, const std::string& topic, std::string_view payload,
                  std::int64_t received_us);
  Status on_info(const std::string& id, const std::string& topic, std::string_view payload);
  void place(RobotRecord& r, const io::CdFrame& frame);
  void note(const std::string& line);
  void drop(const std::string& line);

  FleetMapOptions options_;
  mapping::GridGeometry geometry_;
  std::optional<mapping::DetectionGrid> detections_;
  std::map<std::string, RobotRecord> robots_;
  LogHistogram latency_ms_;  ///< fixed memory however long the master runs
  long malformed_ = 0;
  long frames_ = 0;
  long messages_ = 0;
  bool dirty_ = false;
};

struct MasterOptions {
  ClientOptions client;          ///< client_id defaults to `stereomap-master`; session persistent
  FleetMapOptions map;
  int checkpoint_ms = 2000;      ///< maps rewritten at most this often while frames come
  /// Called after each checkpoint's files were written (on the checkpoint's thread), and after
  /// the last one.
  std::function<void()> on_checkpoint;
};

/// Connects to the broker with a persistent session, subscribes to every robot's topics and
/// feeds FleetMap until `stop` is set; then writes everything received and returns. A lost
/// link is retried every second. Fails when the first connection is refused or fails.
Status run_master(const MasterOptions& options, const std::atomic<bool>& stop);

}  // namespace stereomap::fleet
