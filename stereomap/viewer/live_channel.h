#pragma once
// Live mode: the mapping run pushes each frame it wrote to map.cd into a LiveChannel; the
// viewer's server streams them to every open page as Server-Sent Events, each frame as the
// `.cd` text map.cd holds for it (one format, read by the page's one `.cd` parser), and serves
// the latest left image and disparity thumbnail at fixed URLs. See docs/viewer.md ("Live API").
//
// Typical use by a run (one producer thread; any thread may call any method):
//
//   auto live = viewer::LiveChannel::create({}).value();
//   auto server = viewer::Server::start({.outdir = outdir, .port = 8080}, live).value();
//   for (each frame) {
//     ... append the frame to map.cd and flush it ...
//     live->push_frame(cd_frame, misses);               // after map.cd has it (see push_frame)
//     live->set_left_image_png(io::encode_thumbnail(left, {}).value());
//   }
//   live->close();                                      // pages show "run finished"
//
// The producer never waits for a page: push_frame formats the event, appends it to a bounded
// ring under a short lock and returns. A page that reads too slowly falls behind the ring and is
// told to resynchronise (it reloads map.cd, which has every frame), so memory stays bounded
// whatever the clients do.

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <condition_variable>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "stereomap/core/status.h"
#include "stereomap/io/plane_data.h"

namespace stereomap::viewer {

/// Where a fleet master's frame came from (`master --serve`): the robot, and the frame's index
/// in that robot's robots/ID/map.cd (0, 1, ...), by which a page joins it to the file. A run's
/// own frames have none: the channel's sequence numbers join them to its map.cd.
struct LiveRobotFrame {
  std::string robot_id;    ///< 1 to 64 of [A-Za-z0-9_-] (fleet::validate_robot_id)
  std::int64_t index = 0;  ///< frame index in robots/ID/map.cd, >= 0
};

struct LiveChannelOptions {
  int resolution_mm = 100;                   ///< cell side sent to pages, mm; [1, 10000]
  std::size_t max_buffered_bytes = 8u << 20;  ///< ring size in bytes of event text; [64 KiB, 1 GiB]
  int max_buffered_frames = 4096;             ///< ring size in frames; [16, 1000000]
  int keepalive_ms = 5000;  ///< idle streams get a comment this often, ms, so dead ones are noticed; [100, 60000]
};

[[nodiscard]] Status validate(const LiveChannelOptions&);

/// Counters for the run's summary or a test; read with LiveChannel::stats().
struct LiveStats {
  std::int64_t frames_pushed = 0;
  std::int64_t frames_evicted = 0;   ///< dropped from the ring to keep it bounded
  std::int64_t resyncs = 0;          ///< streams that fell behind the ring and were told to reload
  /// Cells with a non-finite probability, sent as map.cd has them: 1.0000 (io::format_cd_frame).
  std::int64_t cells_nonfinite = 0;
  std::int64_t image_updates = 0;    ///< calls to set_left_image_png / set_disparity_png
  int subscribers = 0;               ///< streams open now
  std::size_t buffered_bytes = 0;    ///< event text held in the ring now
};

class LiveSubscription;

/// Thread-safe hub between one producer (the mapping run) and any number of event streams.
/// Made with create() and shared (the server keeps a reference while it serves).
class LiveChannel : public std::enable_shared_from_this<LiveChannel> {
 public:
  static Expected<std::shared_ptr<LiveChannel>> create(const LiveChannelOptions& options);

  /// Appends a frame and returns its sequence number (0, 1, 2, … in push order). Call it once per
  /// frame written to map.cd, after that frame is flushed, with what the writer was given
  /// (io::PlaneDataWriter::write's frame and misses), so that stream frame n is the n-th frame
  /// of map.cd and its event carries the bytes map.cd holds for it (io::format_cd_frame).
  /// Cost: formatting plus a short lock.
  std::int64_t push_frame(const io::CdFrame& frame,
                          const std::vector<mapping::CellIndex>* misses = nullptr);
  /// A fleet master's frame: as push_frame, its text headed by a `#robot ID INDEX` line.
  std::int64_t push_robot_frame(const LiveRobotFrame& robot, const io::CdFrame& frame);

  /// Replaces the latest left image (PNG bytes); served at /live/left.png. Pages are told a new
  /// one exists and fetch it when they are ready, so frequent calls cost nothing per page.
  void set_left_image_png(std::string png);
  /// Replaces the latest disparity thumbnail (PNG bytes); served at /live/disparity.png.
  void set_disparity_png(std::string png);
  /// Sets (or replaces) the camera field of view that pages draw at the current pose.
  void set_camera_fov(const CameraFov& fov);

  /// Ends the run: streams send what is left, then an `end` event, and finish. Further pushes
  /// are ignored (and return -1).
  void close();
  /// After close(): waits until every open stream has finished, at most `timeout`. Call it
  /// before stopping the server, whose stop() would otherwise cut a stream's last events.
  void wait_for_streams(std::chrono::milliseconds timeout) const;

  /// The latest images (empty pointer when none was set yet).
  [[nodiscard]] std::shared_ptr<const std::string> left_image_png() const;
  [[nodiscard]] std::shared_ptr<const std::string> disparity_png() const;

  [[nodiscard]] LiveStats stats() const;
  [[nodiscard]] const LiveChannelOptions& options() const { return options_; }

  /// Opens an event stream that starts at frame `first_seq` (frames before the ring's oldest are
  /// gone: the stream then begins with a `resync` event). Without a value it starts at the
  /// oldest frame still held. Used by the server, one per connected page.
  std::unique_ptr<LiveSubscription> subscribe(std::optional<std::int64_t> first_seq);

 private:
  friend class LiveSubscription;
  explicit LiveChannel(const LiveChannelOptions& options) : options_(options) {}
  std::int64_t push_text(const std::string& data, std::int64_t nonfinite_cells);

  struct Event {
    std::int64_t seq;
    std::shared_ptr<const std::string> text;
  };

  LiveChannelOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Event> ring_;        // frames [oldest_seq_, next_seq_)
  std::int64_t oldest_seq_ = 0;
  std::int64_t next_seq_ = 0;
  std::size_t ring_bytes_ = 0;
  std::shared_ptr<const std::string> left_png_;
  std::shared_ptr<const std::string> disparity_png_;
  std::uint64_t images_version_ = 0;  // bumped by either image setter
  std::optional<CameraFov> fov_;
  std::uint64_t fov_version_ = 0;
  bool closed_ = false;
  LiveStats stats_;
};

/// One page's view of the channel: yields Server-Sent-Event text to write to its connection.
class LiveSubscription {
 public:
  enum class Next {
    kData,     ///< text was appended to `out`: write it
    kIdle,     ///< nothing new within the wait: check the connection and call again
    kFinished  ///< the run ended and everything was sent (`out` has the final events)
  };

  ~LiveSubscription();
  LiveSubscription(const LiveSubscription&) = delete;
  LiveSubscription& operator=(const LiveSubscription&) = delete;

  /// Waits up to `wait` for news and appends its event text to `out`: `hello` first, then
  /// `frame` events (in order, at most about `max_bytes` per call), `images`, `fov`, `resync`
  /// when this stream fell behind the ring, and `end` after the last frame of a closed run.
  Next next(std::chrono::milliseconds wait, std::string& out, std::size_t max_bytes = 256u << 10);

  /// The sequence number of the next frame this stream will send.
  [[nodiscard]] std::int64_t cursor() const { return cursor_; }

 private:
  friend class LiveChannel;
  LiveSubscription(std::shared_ptr<LiveChannel> channel, std::int64_t cursor)
      : channel_(std::move(channel)), cursor_(cursor) {}

  std::shared_ptr<LiveChannel> channel_;
  std::int64_t cursor_;
  bool hello_sent_ = false;
  bool finished_ = false;
  std::uint64_t images_seen_ = 0;
  std::uint64_t fov_seen_ = 0;
  std::chrono::steady_clock::time_point last_write_ = std::chrono::steady_clock::now();
};

/// The data of a `frame` event: the frame's `.cd` text (io::format_cd_frame; the bytes map.cd
/// holds for it), after a `#robot ID INDEX` line for a master's frame; exposed for tests. A
/// `.cd` reader skips the `#robot` line as a comment. Format: docs/viewer.md ("Live API").
std::string frame_event_data(const io::CdFrame& frame, const std::vector<mapping::CellIndex>* misses,
                             const LiveRobotFrame* robot = nullptr);

/// The SSE field lines of `data`: each of its lines as a `data: ` line, so that a browser's
/// EventSource, which joins them with '\n' and drops the last line end, gives back `data`
/// without its final '\n' (a `.cd` text always ends with one).
std::string sse_data_lines(std::string_view data);

/// `text` as a JSON string, quotes included (", \ and control characters escaped).
std::string json_quoted(std::string_view text);

}  // namespace stereomap::viewer
