#include "stereomap/viewer/server.h"

#include <dirent.h>
#include <fcntl.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <httplib.h>

#include "stereomap/viewer/assets.h"
#include "stereomap/viewer/url_paths.h"

namespace stereomap::viewer {
namespace {

// How long an event stream waits for news before it checks for a stop or a dead client. Bounds
// how long stop() takes with pages open.
constexpr std::chrono::milliseconds kStreamPoll{250};
constexpr std::size_t kFileChunk = 64u << 10;

// Per read of a request's header or body: a client silent for longer is dropped.
constexpr int kReadTimeoutS = 2;

// Calls fn(fd, peer) for every connection accepted on `port`. httplib keeps no list of its
// connections, so they are found among the process's open sockets: a connected TCP socket whose
// own port is the server's can only have come from its accept().
template <class Fn>
void for_each_connection(int port, Fn&& fn) {
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return;
  while (const dirent* entry = ::readdir(dir)) {
    int fd = -1;
    const std::string_view name(entry->d_name);
    if (std::from_chars(name.data(), name.data() + name.size(), fd).ec != std::errc() ||
        fd == ::dirfd(dir)) {
      continue;
    }
    sockaddr_storage local{};
    sockaddr_storage peer{};
    socklen_t local_len = sizeof local;
    socklen_t peer_len = sizeof peer;
    int type = 0;
    socklen_t type_len = sizeof type;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &local_len) != 0 ||
        ::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &type_len) != 0 || type != SOCK_STREAM ||
        ::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &peer_len) != 0) {
      continue;
    }
    int local_port = -1;
    if (local.ss_family == AF_INET) {
      local_port = ntohs(reinterpret_cast<const sockaddr_in*>(&local)->sin_port);
    } else if (local.ss_family == AF_INET6) {
      local_port = ntohs(reinterpret_cast<const sockaddr_in6*>(&local)->sin6_port);
    }
    if (local_port == port) fn(fd, peer);
  }
  ::closedir(dir);
}

// Shuts down (without closing: httplib does that) every connection accepted on `port`, so that
// threads blocked reading a slow client return at once.
void shut_down_connections(int port) {
  for_each_connection(port, [](int fd, const sockaddr_storage&) { ::shutdown(fd, SHUT_RDWR); });
}

// The client a connection comes from: its IP address without the port.
std::string peer_address(const sockaddr_storage& peer) {
  char text[INET6_ADDRSTRLEN] = {};
  if (peer.ss_family == AF_INET) {
    ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(&peer)->sin_addr, text, sizeof text);
  } else if (peer.ss_family == AF_INET6) {
    ::inet_ntop(AF_INET6, &reinterpret_cast<const sockaddr_in6*>(&peer)->sin6_addr, text,
                sizeof text);
  }
  return text;
}

// One thread per connection, started when a connection comes and kept for later ones, at most
// `max` at once; connections beyond that wait for a free thread. httplib's ThreadPool has a
// fixed set of workers, and a dozen clients that trickle a request header a byte at a time hold
// all of them (issue 16); here each slow client holds only its own thread. A client (an IP
// address) may hold at most `per_client` connections: one more is shut down at once, so that one
// client cannot take every thread from the others.
class ConnectionThreads final : public httplib::TaskQueue {
 public:
  ConnectionThreads(std::size_t max, int per_client, int port)
      : max_(max), per_client_(per_client), port_(port) {}
  ~ConnectionThreads() override { shutdown(); }

  // Called by httplib's accept thread right after each accept(), with the job that serves the
  // new connection. httplib does not pass the socket, so it is found among the connections on
  // the port as the one not seen before (by its inode: fd numbers are reused, inodes are not
  // while a socket is open).
  void enqueue(std::function<void()> fn) override {
    std::lock_guard lock(mutex_);
    std::string client;  // the new connection's client; empty when refused (or not found)
    ino_t inode = 0;
    bool found = false;
    for_each_connection(port_, [&](int fd, const sockaddr_storage& peer) {
      struct stat st {};
      if (found || ::fstat(fd, &st) != 0 || open_.count(st.st_ino) > 0) return;
      found = true;
      inode = st.st_ino;
      client = peer_address(peer);
      if (per_client_count_[client] >= per_client_) {
        ::shutdown(fd, SHUT_RDWR);  // the job below then reads end of file and closes it
        client.clear();
      }
    });
    if (found) open_.insert(inode);
    if (!client.empty()) ++per_client_count_[client];
    jobs_.push_back([this, fn = std::move(fn), found, client, inode] {
      fn();  // serves the connection and closes its socket
      if (!found) return;
      std::lock_guard done(mutex_);
      open_.erase(inode);
      if (!client.empty() && --per_client_count_[client] == 0) per_client_count_.erase(client);
    });
    if (jobs_.size() <= idle_) {
      changed_.notify_one();
    } else if (threads_.size() < max_) {
      threads_.emplace_back([this] { work(); });
    }
  }

  void shutdown() override {
    {
      std::lock_guard lock(mutex_);
      shutting_down_ = true;
    }
    changed_.notify_all();
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
  }

 private:
  void work() {
    std::unique_lock lock(mutex_);
    for (;;) {
      ++idle_;
      changed_.wait(lock, [&] { return shutting_down_ || !jobs_.empty(); });
      --idle_;
      if (jobs_.empty()) return;  // shutting down, and every accepted connection was served
      std::function<void()> fn = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      fn();
      lock.lock();
    }
  }

  const std::size_t max_;
  const int per_client_;
  const int port_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;  // only the accept thread adds to it, and shutdown() joins
  std::size_t idle_ = 0;
  bool shutting_down_ = false;
  std::unordered_set<ino_t> open_;  // every connection enqueued and not yet served to its end
  std::unordered_map<std::string, int> per_client_count_;  // open connections per IP address
};

void not_found(httplib::Response& res) {
  res.status = 404;
  res.set_content("not found\n", "text/plain; charset=utf-8");
}

// An open file that closes itself when the last response chunk is written.
struct OpenFile {
  int fd = -1;
  std::vector<char> buffer;
  ~OpenFile() {
    if (fd >= 0) ::close(fd);
  }
};

std::optional<std::int64_t> parse_seq(const std::string& text) {
  std::int64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || value < 0) return std::nullopt;
  return value;
}

// Serves a regular file by streaming it: map.cd of a long run can be tens of MB, and during a
// live run it grows, so the length is the one seen when the request came in.
void serve_file(const std::filesystem::path& path, httplib::Response& res) {
  auto file = std::make_shared<OpenFile>();
  // O_NOFOLLOW: `path` is canonical, so a symlink here means it was swapped in after the check.
  // O_NONBLOCK: a FIFO swapped in the same way must not hang a worker thread.
  file->fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  struct stat st {};
  if (file->fd < 0 || ::fstat(file->fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    not_found(res);
    return;
  }
  const std::string type(content_type_for(path.filename().string()));
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    res.set_content("", type);
    return;
  }
  res.set_content_provider(
      size, type,
      [file](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        file->buffer.resize(kFileChunk);
        const std::size_t want = std::min(length, kFileChunk);
        const ssize_t got =
            ::pread(file->fd, file->buffer.data(), want, static_cast<off_t>(offset));
        // A file that shrank while being sent ends the response (the client sees it short).
        if (got <= 0) return false;
        return sink.write(file->buffer.data(), static_cast<std::size_t>(got));
      },
      [file](bool) {});
}

}  // namespace

Status validate(const ServerOptions& o) {
  if (o.outdir.empty()) return Status::error("view: OUTDIR is empty");
  if (o.port < 0 || o.port > 65535) {
    return Status::error("port = " + std::to_string(o.port) + ": must be in [0, 65535]");
  }
  if (o.threads < 4 || o.threads > 1024) {
    return Status::error("threads = " + std::to_string(o.threads) + ": must be in [4, 1024]");
  }
  if (o.max_connections_per_client < 1 || o.max_connections_per_client > 1024) {
    return Status::error("max_connections_per_client = " +
                         std::to_string(o.max_connections_per_client) + ": must be in [1, 1024]");
  }
  if (o.max_event_streams < 1 || o.max_event_streams > o.threads - 3) {
    return Status::error("max_event_streams = " + std::to_string(o.max_event_streams) +
                         ": must be in [1, threads - 3 = " + std::to_string(o.threads - 3) + "]");
  }
  if (o.bind_address.empty()) return Status::error("bind = \"\": must be an IP address");
  return Status::ok();
}

Expected<std::unique_ptr<Server>> Server::start(const ServerOptions& options,
                                                std::shared_ptr<LiveChannel> live,
                                                std::shared_ptr<const RobotLayers> robots) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  std::error_code ec;
  const auto status = std::filesystem::status(options.outdir, ec);
  if (ec || !std::filesystem::exists(status)) {
    return Status::error(options.outdir.string() + ": no such folder (OUTDIR must be a run's " +
                         "output folder)");
  }
  if (!std::filesystem::is_directory(status)) {
    return Status::error(options.outdir.string() + ": not a folder (OUTDIR must be a run's " +
                         "output folder)");
  }
  std::unique_ptr<Server> server(new Server());
  server->options_ = options;
  server->outdir_ = std::filesystem::canonical(options.outdir, ec);
  if (ec) return Status::error(options.outdir.string() + ": " + ec.message());
  server->live_ = std::move(live);
  server->robots_ = std::move(robots);
  server->loopback_ = is_loopback_address(options.bind_address);
  server->http_ = std::make_unique<httplib::Server>();
  httplib::Server& http = *server->http_;
  // httplib makes the queue in listen_after_bind(), after the port is bound and known.
  http.new_task_queue = [raw = server.get()] {
    return new ConnectionThreads(static_cast<std::size_t>(raw->options_.threads),
                                 raw->options_.max_connections_per_client, raw->port_);
  };
  // Each read of a header line or of a body waits at most this long for the client.
  http.set_read_timeout(kReadTimeoutS, 0);
  // httplib sets SO_REUSEPORT by default, which lets a second server bind the same port and
  // share its connections; SO_REUSEADDR alone still allows a quick restart after a stop.
  http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  // Browsers keep idle connections open and each holds a worker thread; two seconds frees them
  // soon after a page stops asking.
  http.set_keep_alive_timeout(2);
  http.set_default_headers({
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
      {"Content-Security-Policy",
       "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; "
       "frame-ancestors 'none'"},
  });
  server->install_routes();

  const std::string host = options.bind_address == "localhost" ? "127.0.0.1" : options.bind_address;
  if (options.port == 0) {
    server->port_ = http.bind_to_any_port(host);
  } else if (http.bind_to_port(host, options.port)) {
    server->port_ = options.port;
  } else {
    server->port_ = -1;
  }
  if (server->port_ <= 0) {
    return Status::error("cannot listen on " + options.bind_address + ":" +
                         std::to_string(options.port) +
                         " (port in use, not permitted, or not an address of this machine)");
  }
  Server* raw = server.get();
  server->thread_ = std::thread([raw] { raw->http_->listen_after_bind(); });
  // stop() is only effective once the accept loop runs, so wait for it here (it starts at once;
  // the limit only guards against a library that never reports running).
  for (int k = 0; k < 5000 && !http.is_running(); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!http.is_running()) {
    server->stop();
    return Status::error("the HTTP server did not start on " + server->url());
  }
  return server;
}

Server::~Server() { stop(); }

std::string Server::url() const {
  const bool v6 = options_.bind_address.find(':') != std::string::npos;
  const std::string host = v6 ? "[" + options_.bind_address + "]" : options_.bind_address;
  return "http://" + host + ":" + std::to_string(port_) + "/";
}

void Server::stop() {
  // Serialised: two threads must not both join the serving thread.
  std::lock_guard lock(stop_mutex_);
  stopping_ = true;
  if (http_) http_->stop();
  // The accept loop has ended (its socket is closed); a client in the middle of sending a
  // request would otherwise hold its thread, and so this join, as long as it keeps sending.
  if (port_ > 0) shut_down_connections(port_);
  if (thread_.joinable()) thread_.join();
}

void Server::install_routes() {
  // Runs before httplib reads a request body, so that a POST is refused at once instead of after
  // a read timeout.
  http_->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (req.method != "GET" && req.method != "HEAD") {
      res.status = 405;
      res.set_header("Allow", "GET, HEAD");
      res.set_content("only GET and HEAD are served\n", "text/plain; charset=utf-8");
      return httplib::Server::HandlerResponse::Handled;
    }
    // Nothing here takes a body: refuse one before httplib reads it, so that a client cannot
    // hold a thread by sending it slowly.
    if ((req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0") ||
        req.has_header("Transfer-Encoding")) {
      res.status = 413;
      res.set_header("Connection", "close");
      res.set_content("requests here have no body\n", "text/plain; charset=utf-8");
      return httplib::Server::HandlerResponse::Handled;
    }
    // DNS rebinding: a page from elsewhere whose host name was re-pointed at 127.0.0.1 would
    // send its own Host; refuse it so that only pages from this server can read the run.
    if (loopback_ && !is_loopback_host_header(req.get_header_value("Host"))) {
      res.status = 403;
      res.set_content("forbidden: Host must be a loopback address\n", "text/plain; charset=utf-8");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http_->Get(".*", [this](const httplib::Request& req, httplib::Response& res) {
    // Run files change while a live run writes them; the page's assets change with the binary.
    res.set_header("Cache-Control", "no-cache");
    // Route on the raw target, not httplib's decoded path: the decoder below refuses encoded
    // separators, which a decoded path can no longer tell apart from real ones.
    const std::string raw = req.target.substr(0, req.target.find('?'));
    if (raw.rfind("/run/", 0) == 0) {
      auto decoded = decode_url_path(std::string_view(raw).substr(5));
      if (!decoded) return not_found(res);
      auto file = resolve_file_under(outdir_, *decoded);
      if (!file) return not_found(res);
      return serve_file(*file, res);
    }
    if (raw == "/api/info") {
      const std::string body = std::string("{\"live\":") + (live_ ? "true" : "false") +
                               ",\"run\":" + json_quoted(outdir_.filename().string()) +
                               (robots_ ? ",\"master\":true}" : "}");
      res.set_content(body, "application/json");
      return;
    }
    if (raw == "/api/robots") {
      if (!robots_) return not_found(res);
      // The channel's count first: every frame before it was written to its robot's map.cd
      // before it was pushed, and its robot added to the layers before that.
      const std::int64_t next_seq = live_ ? live_->stats().frames_pushed : 0;
      res.set_content(robots_->json(next_seq), "application/json");
      return;
    }
    if (raw.rfind("/live/", 0) == 0) {
      if (!live_) return not_found(res);
      if (raw == "/live/left.png" || raw == "/live/disparity.png") {
        auto png = raw == "/live/left.png" ? live_->left_image_png() : live_->disparity_png();
        if (!png) return not_found(res);
        res.headers.erase("Cache-Control");
        res.set_header("Cache-Control", "no-store");
        res.set_content(*png, "image/png");
        return;
      }
      if (raw != "/live/events") return not_found(res);
      if (event_streams_.fetch_add(1) >= options_.max_event_streams) {
        --event_streams_;
        res.status = 503;
        res.set_header("Retry-After", "5");
        res.set_content("too many live pages open\n", "text/plain; charset=utf-8");
        return;
      }
      // A reconnecting browser says where it was (Last-Event-ID, the last frame it got); a page
      // that loaded map.cd first asks for the frames after it (?from=N).
      std::optional<std::int64_t> first;
      if (req.has_header("Last-Event-ID")) {
        if (auto last = parse_seq(req.get_header_value("Last-Event-ID"))) first = *last + 1;
      } else if (req.has_param("from")) {
        first = parse_seq(req.get_param_value("from"));
      }
      std::shared_ptr<LiveSubscription> sub = live_->subscribe(first);
      res.headers.erase("Cache-Control");
      res.set_header("Cache-Control", "no-store");
      // The type must be exactly text/event-stream: httplib does not compress that one, and a
      // compressor would hold events back.
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, sub](std::size_t, httplib::DataSink& sink) {
            if (stopping_) return false;
            std::string out;
            const LiveSubscription::Next next = sub->next(kStreamPoll, out);
            if (!out.empty() && !sink.write(out.data(), out.size())) return false;
            if (next == LiveSubscription::Next::kFinished) sink.done();
            return true;
          },
          [this, sub](bool) { --event_streams_; });
      return;
    }
    const std::string_view asset_path = raw == "/" ? std::string_view("/index.html") : raw;
    for (const EmbeddedFile& asset : embedded_files()) {
      if (asset.path == asset_path) {
        res.set_content(asset.bytes.data(), asset.bytes.size(),
                        std::string(content_type_for(asset.path)));
        return;
      }
    }
    not_found(res);
  });
}

}  // namespace stereomap::viewer
