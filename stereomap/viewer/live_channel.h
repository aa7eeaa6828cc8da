#pragma once
// Live mode: the mapping run pushes each frame's new cells, pose and objects into a LiveChannel;
// the viewer's server streams them to every open page as Server-Sent Events, and serves the
// latest left image and disparity thumbnail at fixed URLs. See docs/viewer.md ("Live API").
//
// Typical use by a run (one producer thread; any thread may call any method):
//
//   auto live = viewer::LiveChannel::create({}).value();
//   auto server = viewer::Server::start({.outdir = outdir, .port = 8080}, live).value();
//   for (each frame) {
//     ... append the frame to map.cd and flush it ...
//     live->push_frame(frame);                          // after map.cd has it (see push_frame)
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

/// One cell of an object, as in a `.cd` cells line.
struct LiveCell {
  int x = 0;                  ///< world cell index (contracts.md cell convention)
  int y = 0;                  ///< world cell index
  float probability = 1.0f;   ///< occupancy after this frame's update, [0, 1]; 1 without overlay
};

/// One detected object (a `.cd` record): its range and its cells.
struct LiveObject {
  int distance_mm = 0;  ///< range of the plane, mm
  std::vector<LiveCell> cells;
};

/// One frame: the robot's pose and the objects detected in it (empty: nothing detected).
struct LiveFrame {
  int robot_x = 0;    ///< robot's world cell x
  int robot_y = 0;    ///< robot's world cell y
  int theta_deg = 0;  ///< heading, whole degrees; normalised to [0, 359]
  std::vector<LiveObject> objects;
  /// A fleet master's frame (`master --serve`): the robot it came from, and its index in that
  /// robot's robots/ID/map.cd (0, 1, …), by which a page joins it to the file. Empty for a
  /// run's own frames, which the channel's sequence numbers join to its map.cd.
  std::string robot_id;
  std::int64_t robot_frame = -1;
};

/// A .cd frame as the channel takes it (cells, poses and ranges as in the file).
LiveFrame live_frame_of(const io::CdFrame& frame);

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
  std::int64_t cells_rejected = 0;   ///< cells with a non-finite probability, not sent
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
  /// frame written to map.cd, after that frame is flushed, so that stream frame n is the n-th
  /// frame of map.cd (a page joins the two at that index). Cost: formatting plus a short lock.
  std::int64_t push_frame(const LiveFrame& frame);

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

/// Formats one frame as the JSON of a `frame` event (`{"pose":[x,y,theta],"objects":[{"d":mm,
/// "cells":[x,y,p,…]},…]}`, with `"robot":"ID","frame":N,` first for a master's frame; the
/// sequence number travels in the event's `id:`); exposed for tests.
/// Cells with a non-finite probability are left out and counted in `rejected_cells`;
/// probabilities are clamped to [0, 1] and written with 4 decimals as in `.cd`.
std::string format_frame_json(const LiveFrame& frame, std::int64_t& rejected_cells);

/// `text` as a JSON string, quotes included (", \ and control characters escaped).
std::string json_quoted(std::string_view text);

}  // namespace stereomap::viewer
