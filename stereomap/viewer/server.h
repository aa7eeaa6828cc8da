#pragma once
// The map viewer's HTTP server (cpp-httplib): the page's embedded assets, the files of one run
// folder, and, in live mode, a LiveChannel's event stream and images.
//
// URLs:
//   /                       the page (index.html); other assets at /<name> (/app.mjs, ...)
//   /run/<path>             a regular file inside OUTDIR (map.cd, map.pgm, gt/map.yaml,
//                           thumbs/000012-left.jpg, ...)
//   /api/info               JSON: {"live": bool, "run": "<folder name>"}, "master": true with
//                           robot layers
//   /api/robots             a fleet master's robots (RobotLayers::json; 404 without them)
//   /live/events            Server-Sent Events from the LiveChannel (404 without one)
//   /live/left.png          latest left image, /live/disparity.png the disparity thumbnail
// Anything else, and any path that leaves OUTDIR (`..`, `%2e%2e`, `%2f`, absolute paths,
// symlinks out), is 404. Directories are never listed. Only GET and HEAD are answered.

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "stereomap/core/status.h"
#include "stereomap/viewer/live_channel.h"
#include "stereomap/viewer/robot_layers.h"

namespace httplib {
class Server;
}

namespace stereomap::viewer {

struct ServerOptions {
  std::filesystem::path outdir;            ///< run folder to serve; must exist and be a folder
  std::string bind_address = "127.0.0.1";  ///< IP literal or "localhost"; not loopback: see
                                           ///< is_loopback_address() and warn the user
  int port = 8080;                         ///< TCP port; 0 picks a free one (read port()); [0, 65535]
  /// Connections served at once, each on its own thread (started as connections come); more
  /// wait for a free one. A client trickling its request holds one thread, not the server;
  /// [4, 1024].
  int threads = 128;
  /// Connections one client (IP address) may hold at once, of `threads`; one more is closed at
  /// once, so that a client trickling requests on many connections leaves threads for others.
  /// A browser uses up to 6 per page, plus the event streams; [1, 1024] (more than `threads`
  /// is the same as `threads`).
  int max_connections_per_client = 32;
  int max_event_streams = 4;  ///< live pages open at once (each holds a thread); more get 503;
                              ///< [1, threads - 3]
};

[[nodiscard]] Status validate(const ServerOptions&);

/// A running server. start() binds and serves on a background thread; stop() (or the
/// destructor) ends it, closing event streams within a quarter of a second.
class Server {
 public:
  /// Validates the options, checks OUTDIR, binds (the error names the address and port) and
  /// starts serving. `live` may be null (offline viewing of a finished run). `robots`: a fleet
  /// master's folder, whose page shows a layer per robot (`live` then carries every robot's
  /// frames, each with its robot id).
  static Expected<std::unique_ptr<Server>> start(const ServerOptions& options,
                                                 std::shared_ptr<LiveChannel> live = nullptr,
                                                 std::shared_ptr<const RobotLayers> robots = nullptr);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound port (the chosen one when options.port was 0).
  [[nodiscard]] int port() const { return port_; }
  /// "http://127.0.0.1:8080/" (IPv6 addresses in brackets).
  [[nodiscard]] std::string url() const;
  /// The canonical run folder being served.
  [[nodiscard]] const std::filesystem::path& outdir() const { return outdir_; }

  /// Stops accepting, ends open streams and joins the serving thread. Idempotent; thread-safe,
  /// but not async-signal-safe (call it from a normal thread, e.g. after sigwait()).
  void stop();

 private:
  Server() = default;
  void install_routes();

  ServerOptions options_;
  std::filesystem::path outdir_;
  std::shared_ptr<LiveChannel> live_;
  std::shared_ptr<const RobotLayers> robots_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  int port_ = 0;
  bool loopback_ = true;
  std::mutex stop_mutex_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> event_streams_{0};
};

}  // namespace stereomap::viewer
