#include "stereomap/viewer/server.h"

#include <arpa/inet.h>
#include <poll.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include <atomic>
#include <httplib.h>

#include "stereomap/viewer/assets.h"
#include "stereomap/viewer/sse_test_util.h"

namespace stereomap::viewer {
namespace {

namespace fs = std::filesystem;

struct Reply {
  int status = 0;
  std::string head;  // status line and headers
  std::string body;  // raw (not de-chunked)
  [[nodiscard]] std::string header(const std::string& name) const {
    std::istringstream in(head);
    std::string line;
    std::string lname = name;
    std::transform(lname.begin(), lname.end(), lname.begin(), ::tolower);
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string key = line.substr(0, colon);
      std::transform(key.begin(), key.end(), key.begin(), ::tolower);
      if (key == lname) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
    return "";
  }
};

// Sends `request` byte for byte (no client library that could normalise the path) to
// address:port and reads the reply until the server closes.
Reply send_raw(int port, const std::string& request, const char* address = "127.0.0.1") {
  Reply reply;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  EXPECT_GE(fd, 0);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, address, &addr.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    reply.status = -1;  // refused
    return reply;
  }
  EXPECT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(request.size()));
  std::string all;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    all.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const auto split = all.find("\r\n\r\n");
  reply.head = all.substr(0, split);
  reply.body = split == std::string::npos ? "" : all.substr(split + 4);
  if (all.rfind("HTTP/1.1 ", 0) == 0) reply.status = std::stoi(all.substr(9, 3));
  return reply;
}

Reply get(int port, const std::string& target, const std::string& host = "127.0.0.1",
          const std::string& method = "GET") {
  return send_raw(port, method + " " + target + " HTTP/1.1\r\nHost: " + host +
                            "\r\nConnection: close\r\n\r\n");
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

class ViewerServer : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    base_ = fs::temp_directory_path() /
            ("viewer-server-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    run_ = base_ / "run";
    fs::create_directories(run_ / "gt");
    write(run_ / "map.cd", "# stereomap-cd 1 resolution_mm=100\n1 2 90 1 1500\n3 4 0.5000;\n\n");
    write(run_ / "gt" / "map.yaml", "image: map.pgm\nresolution: 0.1\n");
    std::string pgm = "P5\n16 16\n255\n";
    for (int k = 0; k < 256; ++k) pgm.push_back(static_cast<char>(k));
    write(run_ / "map.pgm", pgm);
    write(run_ / "empty.json", "");
    std::string big(1u << 20, '\0');
    std::mt19937 rng(7);
    for (char& c : big) c = static_cast<char>(rng() & 0xff);
    write(run_ / "big.cd", big);
    write(base_ / "secret.txt", "TOP SECRET\n");
    fs::create_symlink(base_ / "secret.txt", run_ / "out.txt");
    fs::create_symlink(base_, run_ / "up");
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(base_);
  }
  static void write(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary) << bytes;
  }
  Server& start(std::shared_ptr<LiveChannel> live = nullptr, ServerOptions o = {},
                std::shared_ptr<const RobotLayers> robots = nullptr) {
    o.outdir = run_;
    o.port = 0;  // ephemeral: tests run in parallel
    auto s = Server::start(o, std::move(live), std::move(robots));
    EXPECT_TRUE(s) << s.status().message();
    server_ = std::move(*s);
    return *server_;
  }

  fs::path base_;
  fs::path run_;
  std::unique_ptr<Server> server_;
};

TEST_F(ViewerServer, ServesTheEmbeddedPageByteForByte) {
  const int port = start().port();
  EXPECT_GT(port, 0);
  const Reply root = get(port, "/");
  ASSERT_EQ(root.status, 200);
  EXPECT_EQ(root.header("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(root.body, read_text(fs::path(STEREOMAP_VIEWER_ASSETS_DIR) / "index.html"));
  ASSERT_FALSE(embedded_files().empty());
  for (const EmbeddedFile& asset : embedded_files()) {
    const Reply r = get(port, std::string(asset.path));
    EXPECT_EQ(r.status, 200) << asset.path;
    EXPECT_EQ(r.body, read_text(fs::path(STEREOMAP_VIEWER_ASSETS_DIR) /
                                std::string(asset.path.substr(1))))
        << asset.path;
  }
  EXPECT_EQ(get(port, "/app.mjs").header("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(get(port, "/viewer.css").header("Content-Type"), "text/css; charset=utf-8");
  EXPECT_EQ(root.header("X-Content-Type-Options"), "nosniff");
  EXPECT_EQ(root.header("Cache-Control"), "no-cache");
}

TEST_F(ViewerServer, ServesRunFilesWithTheirContentTypes) {
  const int port = start().port();
  const Reply cd = get(port, "/run/map.cd");
  ASSERT_EQ(cd.status, 200);
  EXPECT_EQ(cd.header("Content-Type"), "text/plain; charset=us-ascii");
  EXPECT_EQ(cd.body, read_text(run_ / "map.cd"));
  const Reply pgm = get(port, "/run/map.pgm");
  EXPECT_EQ(pgm.header("Content-Type"), "image/x-portable-graymap");
  EXPECT_EQ(pgm.body, read_text(run_ / "map.pgm"));
  const Reply yaml = get(port, "/run/gt/map.yaml?cache=1");
  EXPECT_EQ(yaml.status, 200);
  EXPECT_EQ(yaml.header("Content-Type"), "application/yaml");
  const Reply empty = get(port, "/run/empty.json");
  EXPECT_EQ(empty.status, 200);
  EXPECT_EQ(empty.body, "");
  // A file larger than one streaming chunk arrives whole.
  const Reply big = get(port, "/run/big.cd");
  EXPECT_EQ(big.status, 200);
  EXPECT_EQ(big.header("Content-Length"), std::to_string(1u << 20));
  EXPECT_TRUE(big.body == read_text(run_ / "big.cd"));
  const Reply head = get(port, "/run/map.cd", "127.0.0.1", "HEAD");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.body, "");
}

TEST_F(ViewerServer, EveryTraversalAttemptIs404) {
  const int port = start().port();
  const char* targets[] = {
      "/run/../secret.txt",
      "/run/%2e%2e/secret.txt",
      "/run/%2E%2E/secret.txt",
      "/run/.%2e/secret.txt",
      "/run/..%2fsecret.txt",
      "/run/..%2Fsecret.txt",
      "/run/%2e%2e%2fsecret.txt",
      "/run/gt%2fmap.yaml",  // an encoded slash is refused even when it would stay inside
      "/run/..%5csecret.txt",
      "/run/%252e%252e/secret.txt",  // double encoding: a file literally named "%2e%2e"
      "/run/gt/../../secret.txt",
      "/run/gt/%2e%2e/%2e%2e/secret.txt",
      "/run//etc/passwd",
      "/run/%2fetc%2fpasswd",
      "/run/%2Fetc/passwd",
      "/run/out.txt",         // symlink to a file outside
      "/run/up/secret.txt",   // symlink to a folder outside
      "/run/map.cd%00.txt",
      "/../secret.txt",
      "/%2e%2e/secret.txt",
      "/etc/passwd",
      "http://127.0.0.1/run/../secret.txt",  // absolute-form target
      "/run/",
      "/run",
      "/run/gt",
      "/run/gt/",
      "/run/.",
  };
  for (const char* target : targets) {
    const Reply r = get(port, target);
    EXPECT_EQ(r.status, 404) << target;
    EXPECT_EQ(r.body.find("SECRET"), std::string::npos) << target;
    EXPECT_EQ(r.body.find("root:"), std::string::npos) << target;
  }
}

// `run --save-thumbnails` writes OUTDIR/thumbs (pipeline/thumbnails.h): /run/ serves its files
// as it serves any regular file inside OUTDIR, and nothing that leaves it from there.
TEST_F(ViewerServer, ServesARunsThumbnailsAndNothingOutsideFromThere) {
  fs::create_directories(run_ / "thumbs");
  const std::string jpeg = "\xFF\xD8\xFF\xE0 not really a JPEG";
  write(run_ / "thumbs" / "000000-left.jpg", jpeg);
  write(run_ / "thumbs" / "000000-disparity.png", "\x89PNG not really");
  fs::create_symlink(base_ / "secret.txt", run_ / "thumbs" / "000001-left.jpg");
  const int port = start().port();
  const Reply left = get(port, "/run/thumbs/000000-left.jpg?frame=0");
  ASSERT_EQ(left.status, 200);
  EXPECT_EQ(left.header("Content-Type"), "image/jpeg");
  EXPECT_EQ(left.body, jpeg);
  EXPECT_EQ(get(port, "/run/thumbs/000000-disparity.png").header("Content-Type"), "image/png");
  for (const char* target : {"/run/thumbs/000001-left.jpg", "/run/thumbs/", "/run/thumbs",
                             "/run/thumbs/../../secret.txt", "/run/thumbs/%2e%2e/%2e%2e/secret.txt",
                             "/run/thumbs/..%2f..%2fsecret.txt", "/run/thumbs/000002-left.jpg"}) {
    const Reply r = get(port, target);
    EXPECT_EQ(r.status, 404) << target;
    EXPECT_EQ(r.body.find("SECRET"), std::string::npos) << target;
  }
}

TEST_F(ViewerServer, UnknownRoutesAre404AndLiveRoutesNeedAChannel) {
  const int port = start().port();
  for (const char* target : {"/nothing", "/index.htm", "/api/infox", "/api/robots", "/assets/app.mjs",
                             "/live/events", "/live/left.png", "/live/disparity.png",
                             "/app.mjs/", "/APP.MJS"}) {
    EXPECT_EQ(get(port, target).status, 404) << target;
  }
  const Reply info = get(port, "/api/info");
  EXPECT_EQ(info.status, 200);
  EXPECT_EQ(info.body, "{\"live\":false,\"run\":\"run\"}");
  // Only GET and HEAD are answered.
  const Reply post = get(port, "/", "127.0.0.1", "POST");
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(post.header("Allow"), "GET, HEAD");
  EXPECT_EQ(get(port, "/run/map.cd", "127.0.0.1", "DELETE").status, 405);
}

TEST_F(ViewerServer, RefusesForeignHostHeadersOnTheLoopback) {
  const int port = start().port();
  EXPECT_EQ(get(port, "/", "rebind.example:" + std::to_string(port)).status, 403);
  EXPECT_EQ(get(port, "/run/map.cd", "rebind.example").status, 403);
  EXPECT_EQ(get(port, "/", "localhost:" + std::to_string(port)).status, 200);
  EXPECT_EQ(get(port, "/", "[::1]:" + std::to_string(port)).status, 200);
}

// The local addresses of TCP sockets listening on `port` (from /proc/net/tcp, hex as printed
// there: 0100007F is 127.0.0.1, 00000000 would be every interface).
std::vector<std::string> listening_addresses(int port) {
  std::ifstream in("/proc/net/tcp");
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::string> found;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string sl, local, remote, st;
    fields >> sl >> local >> remote >> st;
    const auto colon = local.find(':');
    if (st == "0A" && std::stoi(local.substr(colon + 1), nullptr, 16) == port) {
      found.push_back(local.substr(0, colon));
    }
  }
  return found;
}

TEST_F(ViewerServer, BindsOnlyTheLoopbackByDefault) {
  EXPECT_EQ(ServerOptions{}.bind_address, "127.0.0.1");
  const int port = start().port();
  EXPECT_EQ(listening_addresses(port), std::vector<std::string>{"0100007F"});
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(port) + "/");
  server_.reset();
  // The check can tell addresses apart: another loopback address shows as such, and the server
  // is not reachable on 127.0.0.1 then.
  ServerOptions o;
  o.bind_address = "127.0.0.2";
  const int port2 = start(nullptr, o).port();
  EXPECT_EQ(listening_addresses(port2), std::vector<std::string>{"0200007F"});
  EXPECT_EQ(send_raw(port2, "GET / HTTP/1.1\r\nHost: 127.0.0.2\r\nConnection: close\r\n\r\n",
                     "127.0.0.1").status,
            -1);
  EXPECT_EQ(send_raw(port2, "GET / HTTP/1.1\r\nHost: 127.0.0.2\r\nConnection: close\r\n\r\n",
                     "127.0.0.2").status,
            200);
}

TEST_F(ViewerServer, MissingOutdirIsAClearError) {
  ServerOptions o;
  o.port = 0;
  o.outdir = base_ / "nope";
  auto s = Server::start(o);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.status().message(),
            (base_ / "nope").string() + ": no such folder (OUTDIR must be a run's output folder)");
  o.outdir = run_ / "map.cd";
  s = Server::start(o);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.status().message(),
            (run_ / "map.cd").string() + ": not a folder (OUTDIR must be a run's output folder)");
}

TEST_F(ViewerServer, BadOptionsAndABusyPortAreClearErrors) {
  ServerOptions o;
  o.outdir = run_;
  o.port = 70000;
  EXPECT_EQ(Server::start(o).status().message(), "port = 70000: must be in [0, 65535]");
  o.port = 0;
  o.threads = 4;
  o.max_event_streams = 2;
  EXPECT_EQ(Server::start(o).status().message(),
            "max_event_streams = 2: must be in [1, threads - 3 = 1]");
  o.max_event_streams = 1;
  o.max_connections_per_client = 0;
  EXPECT_EQ(Server::start(o).status().message(),
            "max_connections_per_client = 0: must be in [1, 1024]");
  const int port = start().port();
  o = {};
  o.outdir = run_;
  o.port = port;
  auto second = Server::start(o);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.status().message(),
            "cannot listen on 127.0.0.1:" + std::to_string(port) +
                " (port in use, not permitted, or not an address of this machine)");
  o.bind_address = "not-an-address";
  o.port = 0;
  EXPECT_FALSE(Server::start(o));
}

io::CdFrame test_frame(int k) {
  io::CdFrame f;
  f.robot_x = k;
  f.robot_y = 0;
  f.robot_theta_deg = 90;
  f.objects.push_back({1, 1000 + k, {{k, 5, 0.25}, {k, 6, 0.75}}});
  return f;
}

// Reads /live/events with httplib's client (it undoes the chunked encoding) until `stop` says so.
std::vector<SseEvent> read_stream(int port, const std::string& path, const httplib::Headers& headers,
                                  const std::function<bool(const std::vector<SseEvent>&)>& stop,
                                  std::string* content_type = nullptr) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10, 0);
  std::string text;
  std::vector<SseEvent> events;
  auto result = client.Get(
      path, headers,
      [&](const httplib::Response& res) {
        if (content_type) *content_type = res.get_header_value("Content-Type");
        return res.status == 200;
      },
      [&](const char* data, std::size_t n) {
        text.append(data, n);
        events = parse_sse(text);
        return !stop(events);
      });
  (void)result;
  return events;
}

int count_frames(const std::vector<SseEvent>& events) {
  return static_cast<int>(std::count_if(events.begin(), events.end(),
                                        [](const SseEvent& e) { return e.event == "frame"; }));
}

TEST_F(ViewerServer, EventStreamDeliversPushedFramesInOrder) {
  auto live = LiveChannel::create({}).value();
  const int port = start(live).port();
  EXPECT_EQ(get(port, "/api/info").body, "{\"live\":true,\"run\":\"run\"}");
  constexpr int kFrames = 50;
  std::string type;
  std::vector<SseEvent> events;
  std::thread reader([&] {
    events = read_stream(port, "/live/events?from=0", {},
                         [](const auto& e) { return !e.empty() && e.back().event == "end"; },
                         &type);
  });
  // The producer runs at its own pace, whether or not the page keeps up.
  for (int k = 0; k < kFrames; ++k) {
    live->push_frame(test_frame(k));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  live->close();
  reader.join();
  EXPECT_EQ(type, "text/event-stream");
  ASSERT_EQ(count_frames(events), kFrames);
  EXPECT_EQ(events.front().event, "hello");
  int k = 0;
  for (const SseEvent& e : events) {
    if (e.event != "frame") continue;
    EXPECT_EQ(e.id, std::to_string(k));
    // The frame's .cd text, less the last line end a browser's EventSource drops.
    EXPECT_EQ(e.data + "\n", io::format_cd_frame(test_frame(k)));
    ++k;
  }
  EXPECT_EQ(events.back().data, "{\"frames\":50}");
}

// `master --serve`: the master's folder, its robots with their layers, and every robot's frames
// in one stream, each naming its robot and its index in robots/ID/map.cd.
TEST_F(ViewerServer, AMastersPageGetsItsRobotsTheirFilesAndTheirFramesTagged) {
  fs::create_directories(run_ / "robots" / "a");
  const std::string cd = "# stereomap-cd 1 resolution_mm=100\n1 2 90 -1 -1\n\n";
  write(run_ / "robots" / "a" / "map.cd", cd);
  auto robots = std::make_shared<RobotLayers>(100.0);
  auto live = LiveChannel::create({}).value();
  robots->update("b", 0, std::nullopt);  // frames came, its description not yet
  robots->update("a", 1, Pose2D{-500, 3000, deg_to_rad(180)});
  live->push_robot_frame({"a", 0}, test_frame(1));
  const int port = start(live, {}, robots).port();
  EXPECT_EQ(get(port, "/api/info").body, "{\"live\":true,\"run\":\"run\",\"master\":true}");
  const Reply list = get(port, "/api/robots");
  EXPECT_EQ(list.status, 200);
  EXPECT_EQ(list.header("Content-Type"), "application/json");
  EXPECT_EQ(list.body,
            "{\"resolution_mm\":100,\"map_version\":0,\"live_next_seq\":1,\"robots\":["
            "{\"id\":\"a\",\"cd\":\"robots/a/map.cd\",\"frames\":1,"
            "\"fleet_pose\":{\"x_mm\":-500,\"y_mm\":3000,\"theta_deg\":180}},"
            "{\"id\":\"b\",\"cd\":\"robots/b/map.cd\",\"frames\":0,\"fleet_pose\":null}]}");
  // A checkpoint and b's description: the next answer says so.
  robots->map_written();
  robots->update("b", 2, Pose2D{0, 0, 0});
  EXPECT_NE(get(port, "/api/robots").body.find("\"map_version\":1,"), std::string::npos);
  EXPECT_NE(get(port, "/api/robots").body.find(
                "\"frames\":2,\"fleet_pose\":{\"x_mm\":0,\"y_mm\":0,\"theta_deg\":0}}"),
            std::string::npos);
  // A robot's layer is its map.cd, served as any file of the folder.
  const Reply file = get(port, "/run/robots/a/map.cd");
  EXPECT_EQ(file.status, 200);
  EXPECT_EQ(file.body, cd);
  live->close();
  const auto events = read_stream(port, "/live/events?from=0", {},
                                  [](const auto& e) { return !e.empty() && e.back().event == "end"; });
  ASSERT_EQ(count_frames(events), 1);
  EXPECT_EQ(events[1].id, "0");
  EXPECT_EQ(events[1].data + "\n", "#robot a 0\n" + io::format_cd_frame(test_frame(1)));
}

TEST_F(ViewerServer, EventStreamResumesAfterLastEventId) {
  auto live = LiveChannel::create({}).value();
  const int port = start(live).port();
  for (int k = 0; k < 10; ++k) live->push_frame(test_frame(k));
  live->close();
  const auto events = read_stream(port, "/live/events?from=0", {{"Last-Event-ID", "6"}},
                                  [](const auto& e) { return !e.empty() && e.back().event == "end"; });
  ASSERT_EQ(count_frames(events), 3);
  EXPECT_EQ(events[1].id, "7");
  const auto from = read_stream(port, "/live/events?from=8", {},
                                [](const auto& e) { return !e.empty() && e.back().event == "end"; });
  ASSERT_EQ(count_frames(from), 2);
  EXPECT_EQ(from[1].id, "8");
}

TEST_F(ViewerServer, ServesTheLatestLiveImages) {
  auto live = LiveChannel::create({}).value();
  const int port = start(live).port();
  EXPECT_EQ(get(port, "/live/left.png").status, 404);  // none yet
  live->set_left_image_png(std::string("\x89PNG-left-1", 11));
  live->set_left_image_png(std::string("\x89PNG-left-2", 11));
  live->set_disparity_png("\x89PNG-disp");
  const Reply left = get(port, "/live/left.png?v=2");
  EXPECT_EQ(left.status, 200);
  EXPECT_EQ(left.header("Content-Type"), "image/png");
  EXPECT_EQ(left.header("Cache-Control"), "no-store");
  EXPECT_EQ(left.body, std::string("\x89PNG-left-2", 11));
  EXPECT_EQ(get(port, "/live/disparity.png").body, "\x89PNG-disp");
  EXPECT_EQ(get(port, "/live/other.png").status, 404);
}

TEST_F(ViewerServer, LimitsOpenStreamsAndStopEndsThem) {
  auto live = LiveChannel::create({}).value();
  ServerOptions o;
  o.max_event_streams = 1;
  const int port = start(live, o).port();
  std::vector<SseEvent> first;
  std::atomic<int> frames_seen{0};
  std::thread holder([&] {
    // Reads until the server goes away: stop() below must end this stream.
    first = read_stream(port, "/live/events", {}, [&](const std::vector<SseEvent>& e) {
      frames_seen = count_frames(e);
      return false;
    });
  });
  for (int k = 0; k < 500 && live->stats().subscribers == 0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(live->stats().subscribers, 1);
  const Reply second = get(port, "/live/events");
  EXPECT_EQ(second.status, 503);
  EXPECT_EQ(second.header("Retry-After"), "5");
  live->push_frame(test_frame(0));
  // The frame reaches the reader before the server stops (stop() does not wait for it to).
  for (int k = 0; k < 500 && frames_seen == 0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  server_->stop();
  holder.join();
  EXPECT_EQ(count_frames(first), 1);
  EXPECT_EQ(live->stats().subscribers, 0);
}

// A connection that sends a request header a byte at a time and never finishes it: the slow
// client of issue 16. `from` is the local address to connect from (loopback is all of 127/8).
int open_trickler(int port, const char* from = "127.0.0.1") {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::inet_pton(AF_INET, from, &local.sin_addr);
  ::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  return fd;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

TEST_F(ViewerServer, AnswersWithin1sWhile64ClientsTrickleTheirHeaders) {
  const int port = start().port();
  const std::string head = "GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ";
  std::vector<int> slow;
  // From two other clients, 32 each (the most one client may hold): the GETs below come from
  // 127.0.0.1.
  for (int k = 0; k < 64; ++k) slow.push_back(open_trickler(port, k % 2 ? "127.0.0.2" : "127.0.0.3"));
  std::atomic<bool> done{false};
  // One byte per connection every 500 ms: faster than the read timeout, so none is dropped.
  std::thread trickle([&] {
    for (std::size_t i = 0; !done; ++i) {
      for (const int fd : slow) {
        const char c = i < head.size() ? head[i] : 'x';
        ::send(fd, &c, 1, MSG_NOSIGNAL);
      }
      for (int k = 0; k < 50 && !done; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // every one has a thread now
  double worst_ms = 0;
  for (int k = 0; k < 5; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const Reply r = get(port, "/api/info");
    worst_ms = std::max(worst_ms, ms_since(t0));
    EXPECT_EQ(r.status, 200);
  }
  std::cerr << "slowest of 5 GETs with 64 trickling connections: " << worst_ms << " ms\n";
  EXPECT_LT(worst_ms, 1000.0);
  // stop() does not wait for the tricklers to finish their headers.
  const auto t0 = std::chrono::steady_clock::now();
  server_->stop();
  const double stop_ms = ms_since(t0);
  std::cerr << "stop() with 64 trickling connections: " << stop_ms << " ms\n";
  EXPECT_LT(stop_ms, 1000.0);
  done = true;
  trickle.join();
  for (const int fd : slow) ::close(fd);
}

// Whether the server closed `fd` within `ms`: a read sees end of file or a reset.
bool closed_by_server(int fd, int ms) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, ms) != 1) return false;
  char c = 0;
  return ::recv(fd, &c, 1, MSG_DONTWAIT) <= 0;
}

// Connections that trickle a request header, a byte each every 300 ms (well inside the read
// timeout), from the moment they are added until the object ends.
class Tricklers {
 public:
  explicit Tricklers(int port) : port_(port), thread_([this] { run(); }) {}
  ~Tricklers() {
    done_ = true;
    thread_.join();
    for (const int fd : fds_) ::close(fd);
  }
  int add(const char* from) {
    const int fd = open_trickler(port_, from);
    ::send(fd, "G", 1, MSG_NOSIGNAL);
    std::lock_guard lock(mutex_);
    fds_.push_back(fd);
    return fd;
  }

 private:
  void run() {
    while (!done_) {
      {
        std::lock_guard lock(mutex_);
        for (const int fd : fds_) ::send(fd, "E", 1, MSG_NOSIGNAL);
      }
      for (int k = 0; k < 30 && !done_; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  const int port_;
  std::mutex mutex_;
  std::vector<int> fds_;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

TEST_F(ViewerServer, OneClientMayHoldAtMost32Connections) {
  const int port = start().port();
  Tricklers slow(port);
  std::vector<int> held;
  for (int k = 0; k < 32; ++k) held.push_back(slow.add("127.0.0.2"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (const int fd : held) EXPECT_FALSE(closed_by_server(fd, 0));
  // The 33rd from the same client is closed at once.
  const int extra = slow.add("127.0.0.2");
  EXPECT_TRUE(closed_by_server(extra, 1000));
  // Another client is served meanwhile.
  EXPECT_EQ(get(port, "/api/info").status, 200);
  // A connection given back makes room for one more.
  ::shutdown(held.back(), SHUT_RDWR);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int again = slow.add("127.0.0.2");
  EXPECT_FALSE(closed_by_server(again, 500));
  for (const int fd : held) EXPECT_FALSE(fd != held.back() && closed_by_server(fd, 0));
  server_->stop();
}

TEST_F(ViewerServer, DropsAClientSilentMidHeaderAfterTheReadTimeout) {
  const int port = start().port();
  const int fd = open_trickler(port);
  const std::string part = "GET / HTTP/1.1\r\nHo";
  ASSERT_EQ(::send(fd, part.data(), part.size(), MSG_NOSIGNAL), static_cast<ssize_t>(part.size()));
  timeval tv{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const auto t0 = std::chrono::steady_clock::now();
  char buf[4096];
  while (::recv(fd, buf, sizeof buf, 0) > 0) {
  }
  const double ms = ms_since(t0);
  ::close(fd);
  std::cerr << "silent client dropped after " << ms << " ms\n";
  // The read timeout is 2 s per read; httplib 0.11.4 drops this client 4.0 s after its last
  // byte (measured on the development machine).
  EXPECT_GE(ms, 1500.0);
  EXPECT_LT(ms, 6000.0);
}

TEST_F(ViewerServer, RefusesARequestBodyWithoutReadingIt) {
  const int port = start().port();
  const auto t0 = std::chrono::steady_clock::now();
  // The body is announced and never sent: reading it would wait for the read timeout.
  const Reply r = send_raw(port,
                           "GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 100\r\n"
                           "Connection: close\r\n\r\n");
  EXPECT_EQ(r.status, 413);
  EXPECT_LT(ms_since(t0), 1000.0);
  const Reply chunked = send_raw(port,
                                 "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n"
                                 "Connection: close\r\n\r\n");
  EXPECT_EQ(chunked.status, 413);
  EXPECT_EQ(get(port, "/api/info").status, 200);  // and no body is fine
}

}  // namespace
}  // namespace stereomap::viewer
