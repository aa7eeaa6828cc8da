// The fleet end to end (docs/fleet.md): robots' `run --publish`, a real Mosquitto broker that the
// test starts on a free loopback port with its own configuration, and `stereomap master`.
// Every robot's robots/ID/map.cd must be byte-equal to the robot's own map.cd without its #free
// lines, the master map
// must hold what `merge` makes of the same runs, and that must survive a master killed with
// SIGKILL, a broker restarted mid-run, and a robot writing under another robot's id. With
// --serve, the master's viewer must list the robots and stream each one's frames as written.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <mosquitto.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "stereomap/core/files.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/viewer/sse_test_util.h"
#include "tests/child_process.h"

namespace stereomap {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Cells = std::set<std::pair<int, int>>;

std::size_t cd_frames(const fs::path& cd) {
  std::error_code ec;
  if (!fs::exists(cd, ec)) return 0;
  auto f = io::read_plane_data(cd);
  return f.has_value() ? f->frames.size() : 0;
}

// World cells a ROS map marks occupied.
Cells occupied(const fs::path& yaml) {
  auto map = io::read_ros_map(yaml);
  EXPECT_TRUE(map.has_value()) << map.status().message();
  Cells cells;
  if (!map) return cells;
  const double res_m = map->resolution_m;
  const int ox = static_cast<int>(std::lround(map->origin_x_m / res_m));
  const int oy = static_cast<int>(std::lround(map->origin_y_m / res_m));
  for (int y = 0; y < map->cells.height(); ++y)
    for (int x = 0; x < map->cells.width(); ++x)
      if (map->cells(x, y) == io::kPgmOccupied) cells.insert({ox + x, oy + y});
  return cells;
}

// A file's bytes, or `otherwise` when it cannot be read.
std::string text_of(const fs::path& p, const std::string& otherwise = "") {
  auto bytes = read_file(p);
  return bytes.has_value() ? *bytes : otherwise;
}

nlohmann::json json_file(const fs::path& p) {
  auto bytes = read_file(p);
  if (!bytes) return {};
  return nlohmann::json::parse(*bytes, nullptr, false);
}

// A Mosquitto broker of the test's own: loopback, a free port, persistence in its folder.
class Broker {
 public:
  Broker(fs::path dir, std::string extra_config) : dir_(std::move(dir)), port_(free_port()) {
    fs::create_directories(dir_);
    std::ofstream conf(dir_ / "mosquitto.conf");
    conf << "listener " << port_ << " 127.0.0.1\n"
         << "persistence true\npersistence_location " << dir_.string() << "/\n"
         << "log_dest file " << (dir_ / "mosquitto.log").string() << "\n"
         // The master's queue while it is down: the default (1000) would drop frames.
         << "max_queued_messages 100000\n"
         << "set_tcp_nodelay true\n"
         << extra_config;
    // Run as root (CI), mosquitto would switch to its own user, which cannot write here.
    if (geteuid() == 0) conf << "user root\n";
  }
  void start() {
    child_ = Child({STEREOMAP_MOSQUITTO, "-c", (dir_ / "mosquitto.conf").string()},
                   dir_ / "mosquitto.out");
    ASSERT_TRUE(wait_until([&] { return port_open(port_); }, 10))
        << "mosquitto did not listen on " << port_ << ": " << text_of(dir_ / "mosquitto.log", "");
  }
  void stop() { child_.stop(SIGTERM); }
  [[nodiscard]] std::string url() const { return "mqtt://127.0.0.1:" + std::to_string(port_); }
  [[nodiscard]] int port() const { return port_; }

 private:
  fs::path dir_;
  int port_;
  Child child_;
};

class FleetE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(fs::exists(STEREOMAP_MOSQUITTO))
        << STEREOMAP_MOSQUITTO << " is missing: the fleet tests need Debian's mosquitto "
        << "(scripts/test.sh installs it)";
    root_ = fs::temp_directory_path() / ("stereomap_fleet_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    // Two small data sets: the corridor with the camera looking right and looking left.
    ASSERT_EQ(cli("simulate --scene corridor --frames 30 --seed 7 --mount-yaw-deg 270 -o " +
                  (root_ / "data_a").string()), 0);
    ASSERT_EQ(cli("simulate --scene corridor --frames 30 --seed 8 --mount-yaw-deg 90 -o " +
                  (root_ / "data_b").string()), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  void SetUp() override {
    dir_ = root_ / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
  }

  static int cli(const std::string& args) {
    const std::string cmd = std::string(STEREOMAP_CLI) + " " + args + " >/dev/null 2>>" +
                            (root_ / "cli.log").string();
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  // `stereomap ARGS` as a child process, its output in dir_/NAME.log.
  Child start(const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), STEREOMAP_CLI);
    return Child(args, dir_ / (name + ".log"));
  }
  Child master(const Broker& b, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"master", "--broker", b.url(), "-o", (dir_ / "master").string(),
                                     "--checkpoint-ms", "200"};
    args.insert(args.end(), extra.begin(), extra.end());
    return start("master", args);
  }
  Child robot(const Broker& b, const std::string& id, const std::string& data,
              std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"run", (root_ / data).string(), "-o", (dir_ / id).string(),
                                     "-q", "--publish", b.url(), "--robot-id", id};
    args.insert(args.end(), extra.begin(), extra.end());
    return start(id, args);
  }
  // The broker most tests use (anonymous clients), started, and a master on it.
  struct BrokerAndMaster {
    Broker broker;
    Child master;
  };
  BrokerAndMaster broker_and_master() {
    Broker broker(dir_ / "broker", "allow_anonymous true\n");
    broker.start();
    Child m = master(broker);
    return {std::move(broker), std::move(m)};
  }
  // The master's log says it is subscribed (the n-th time: a restarted master says it again).
  bool subscribed(std::size_t n = 1) {
    return wait_until([&] {
      const std::string l = log("master");
      std::size_t count = 0;
      for (std::size_t at = l.find("subscribed to"); at != std::string::npos; at = l.find("subscribed to", at + 1)) ++count;
      return count >= n;
    }, 10);
  }
  std::string log(const std::string& name) { return text_of(dir_ / (name + ".log"), ""); }
  // The master has written `frames` frames of robot `id`.
  bool master_has(const std::string& id, std::size_t frames) {
    return cd_frames(dir_ / "master" / "robots" / id / "map.cd") >= frames;
  }
  // robots/ID/map.cd is the robot's map.cd without its #free lines: the frames on MQTT carry
  // the records only (docs/fleet.md).
  void expect_same_cd(const std::string& id) {
    std::string records;
    std::istringstream own(text_of(dir_ / id / "map.cd", "robot's missing"));
    for (std::string line; std::getline(own, line);) {
      if (!line.starts_with("#free")) records += line + "\n";
    }
    EXPECT_EQ(text_of(dir_ / "master" / "robots" / id / "map.cd", "missing"), records)
        << "robots/" << id << "/map.cd";
  }

  static fs::path root_;
  fs::path dir_;
};
fs::path FleetE2E::root_;

TEST_F(FleetE2E, RobotsMapsReachTheMasterWholeAndTheMasterMapIsTheirMerge) {
  auto [broker, m] = broker_and_master();
  ASSERT_TRUE(subscribed()) << log("master");
  // A robot that sends rubbish: counted and dropped, the master goes on.
  {
    mosquitto_lib_init();
    mosquitto* bad = mosquitto_new("bad-robot", true, nullptr);
    ASSERT_EQ(mosquitto_connect(bad, "127.0.0.1", broker.port(), 10), 0);
    const std::string rubbish = "stereomap-frame 1 seq=0 resolution_mm=100\nnot a record\n\n";
    mosquitto_publish(bad, nullptr, "stereomap/robots/zz/frames", static_cast<int>(rubbish.size()),
                      rubbish.data(), 1, false);
    for (int i = 0; i < 20; ++i) mosquitto_loop(bad, 10, 1);
    mosquitto_disconnect(bad);
    mosquitto_destroy(bad);
  }
  Child a = robot(broker, "a", "data_a");
  Child b = robot(broker, "b", "data_b");
  Child c = robot(broker, "c", "data_a", {"--fleet-pose", "3000,-2000,90"});
  EXPECT_EQ(a.wait(), 0) << log("a");
  EXPECT_EQ(b.wait(), 0) << log("b");
  EXPECT_EQ(c.wait(), 0) << log("c");
  for (const char* id : {"a", "b", "c"}) {
    const auto s = json_file(dir_ / id / "summary.json");
    EXPECT_EQ(s["publish"]["frames"], 30) << id;
    EXPECT_EQ(s["publish"]["acknowledged"], 30) << id;
    EXPECT_EQ(s["publish"]["unsent"], 0) << id;
  }
  ASSERT_TRUE(wait_until([&] { return master_has("a", 30) && master_has("b", 30) && master_has("c", 30); }))
      << log("master");
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  for (const char* id : {"a", "b", "c"}) expect_same_cd(id);
  const auto stats = json_file(dir_ / "master" / "master.json");
  EXPECT_EQ(stats["frames"], 90);
  EXPECT_EQ(stats["missing"], 0);
  EXPECT_EQ(stats["malformed"], 1);
  EXPECT_NE(log("master").find("stereomap/robots/zz/frames:"), std::string::npos) << log("master");

  // The master map is the fleet's detections: for robots a and b (fleet pose 0) exactly what
  // `merge` makes of their runs; robot c is run a turned a quarter and moved by (3 m, -2 m).
  ASSERT_EQ(cli("merge " + (dir_ / "a").string() + " " + (dir_ / "b").string() + " -o " +
                (dir_ / "merged").string()), 0);
  Cells expected = occupied(dir_ / "merged" / "detections.yaml");
  ASSERT_GT(expected.size(), 20u);
  for (auto [x, y] : occupied(dir_ / "a" / "detections.yaml")) {
    // Cell centre (x + ½, y + ½)·100 mm turned by 90°: (−(y + ½), x + ½)·100, then moved.
    expected.insert({static_cast<int>(std::floor(-(y + 0.5))) + 30, static_cast<int>(std::floor(x + 0.5)) - 20});
  }
  EXPECT_EQ(occupied(dir_ / "master" / "map.yaml"), expected);
  EXPECT_EQ(occupied(dir_ / "master" / "detections.yaml"), expected);
  EXPECT_TRUE(fs::exists(dir_ / "master" / "map.png"));
  broker.stop();
}

TEST_F(FleetE2E, MasterKilledMidRunAndRestartedLosesAndDoublesNothing) {
  auto [broker, m] = broker_and_master();
  ASSERT_TRUE(subscribed()) << log("master");
  // 30 frames at 10 Hz: 3 s, so the kill lands mid-run.
  Child a = robot(broker, "a", "data_a", {"--realtime"});
  Child b = robot(broker, "b", "data_b", {"--realtime"});
  ASSERT_TRUE(wait_until([&] { return master_has("a", 8); })) << log("master");
  EXPECT_EQ(m.stop(SIGKILL), 128 + SIGKILL);
  const std::size_t at_kill = cd_frames(dir_ / "master" / "robots" / "a" / "map.cd");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // frames queue at the broker
  m = master(broker);
  EXPECT_EQ(a.wait(), 0) << log("a");
  EXPECT_EQ(b.wait(), 0) << log("b");
  ASSERT_TRUE(wait_until([&] { return master_has("a", 30) && master_has("b", 30); })) << log("master");
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  EXPECT_LT(at_kill, 30u) << "the kill came after the run: the test proves nothing";
  expect_same_cd("a");
  expect_same_cd("b");
  const auto stats = json_file(dir_ / "master" / "master.json");
  EXPECT_EQ(stats["frames"], 60);
  EXPECT_EQ(stats["missing"], 0);
  broker.stop();
}

TEST_F(FleetE2E, BrokerRestartedMidRunRobotsReconnectNothingLost) {
  auto [broker, m] = broker_and_master();
  ASSERT_TRUE(subscribed()) << log("master");
  Child a = robot(broker, "a", "data_a", {"--realtime"});
  ASSERT_TRUE(wait_until([&] { return master_has("a", 6); })) << log("master");
  broker.stop();  // SIGTERM: mosquitto saves its persistence file
  const std::size_t at_stop = cd_frames(dir_ / "master" / "robots" / "a" / "map.cd");
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  broker.start();
  EXPECT_EQ(a.wait(), 0) << log("a");
  ASSERT_TRUE(wait_until([&] { return master_has("a", 30); }, 30)) << log("master");
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  expect_same_cd("a");
  const auto s = json_file(dir_ / "a" / "summary.json");
  EXPECT_EQ(s["publish"]["unsent"], 0);
  EXPECT_EQ(s["publish"]["acknowledged"], 30);
  EXPECT_GE(s["publish"]["connects"].get<int>(), 2);
  EXPECT_LT(at_stop, 30u) << "the broker stopped after the run: the test proves nothing";
  broker.stop();
}

TEST_F(FleetE2E, FramesWaitForTheLinkUpToTheQueuesBound) {
  auto [broker, m] = broker_and_master();
  ASSERT_TRUE(subscribed()) << log("master");
  broker.stop();  // the master's session is saved with the broker's database
  // The robot starts with the broker down and keeps 5 frames for it; the rest are dropped.
  Child a = robot(broker, "a", "data_a", {"--realtime", "--publish-queue", "5"});
  ASSERT_TRUE(wait_until([&] { return cd_frames(dir_ / "a" / "map.cd") >= 12; }));
  broker.start();
  EXPECT_EQ(a.wait(), 0) << log("a");
  const auto s = json_file(dir_ / "a" / "summary.json")["publish"];
  const long acknowledged = s["acknowledged"].get<long>();
  EXPECT_GE(s["dropped_queue_full"].get<long>(), 7) << s;  // frames 5..11 at least
  EXPECT_EQ(s["unsent"], s["dropped_queue_full"]) << s;  // what was kept was sent
  EXPECT_EQ(acknowledged + s["unsent"].get<long>(), 30) << s;
  ASSERT_TRUE(wait_until([&] { return master_has("a", static_cast<std::size_t>(acknowledged)); }, 30))
      << log("master");
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  auto got = io::read_plane_data(dir_ / "master" / "robots" / "a" / "map.cd");
  auto own = io::read_plane_data(dir_ / "a" / "map.cd");
  ASSERT_TRUE(got.has_value() && own.has_value());
  ASSERT_EQ(got->frames.size(), static_cast<std::size_t>(acknowledged));
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(got->frames[k], own->frames[k]) << "frame " << k;
  const auto stats = json_file(dir_ / "master" / "master.json")["robots"]["a"];
  EXPECT_EQ(stats["frames"].get<long>() + stats["missing"].get<long>(), stats["next_seq"].get<long>());
  broker.stop();
}

TEST_F(FleetE2E, ARobotCannotWriteIntoAnotherRobotsTopic) {
  // Passwords and an ACL: robot users publish under their own id only (%u), the master reads.
  const fs::path pw = dir_ / "passwords";
  for (const char* user : {"master", "r1", "r2"}) {
    const std::string cmd = std::string("mosquitto_passwd ") + (fs::exists(pw) ? "" : "-c ") + "-b " +
                            pw.string() + " " + user + " secret-" + user;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ofstream(dir_ / (std::string(user) + ".pw")) << "secret-" << user << "\n";
  }
  std::ofstream(dir_ / "acl") << "user master\ntopic read stereomap/robots/#\n\n"
                              << "pattern write stereomap/robots/%u/#\n";
  Broker broker(dir_ / "broker", "allow_anonymous false\npassword_file " + pw.string() +
                                     "\nacl_file " + (dir_ / "acl").string() + "\n");
  broker.start();
  // Without a password the master is refused, in one line.
  Child anonymous = master(broker);
  EXPECT_EQ(anonymous.wait(), 2);
  EXPECT_NE(log("master").find("refused the connection"), std::string::npos) << log("master");
  Child m = master(broker, {"--user", "master", "--password-file", (dir_ / "master.pw").string()});
  ASSERT_TRUE(subscribed()) << log("master");
  // r2 claims to be r1: the broker drops what it publishes under stereomap/robots/r1/.
  Child intruder = start("intruder", {"run", (root_ / "data_a").string(), "-o", (dir_ / "intruder").string(),
                                      "-q", "--publish", broker.url(), "--robot-id", "r1",
                                      "--user", "r2", "--password-file", (dir_ / "r2.pw").string(),
                                      "--publish-wait-s", "2"});
  Child r2 = robot(broker, "r2", "data_b", {"--user", "r2", "--password-file", (dir_ / "r2.pw").string()});
  EXPECT_EQ(intruder.wait(), 0) << log("intruder");
  EXPECT_EQ(r2.wait(), 0) << log("r2");
  ASSERT_TRUE(wait_until([&] { return master_has("r2", 30); })) << log("master");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  expect_same_cd("r2");
  EXPECT_FALSE(fs::exists(dir_ / "master" / "robots" / "r1")) << "r2 wrote into r1's topic";
  broker.stop();
}

TEST_F(FleetE2E, OverTlsWithTheBrokersCa) {
  // A CA of the test's own and a broker certificate for 127.0.0.1 (EC keys: made in ms).
  const std::string d = dir_.string();
  const std::string make_certs =
      "cd " + d + " && openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes "
      "-keyout ca.key -out ca.pem -days 1 -subj /CN=stereomap-test-ca 2>/dev/null && "
      "openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout server.key "
      "-out server.csr -subj /CN=127.0.0.1 2>/dev/null && "
      "printf 'subjectAltName=IP:127.0.0.1' > san.ext && "
      "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem "
      "-days 1 -extfile san.ext 2>/dev/null";
  ASSERT_EQ(std::system(make_certs.c_str()), 0) << make_certs;
  Broker broker(dir_ / "broker", "allow_anonymous true\ncafile " + d + "/ca.pem\ncertfile " + d +
                                     "/server.pem\nkeyfile " + d + "/server.key\n");
  broker.start();
  const std::string tls = "mqtts://127.0.0.1:" + std::to_string(broker.port());
  Child m = start("master", {"master", "--broker", tls, "--cafile", d + "/ca.pem", "-o",
                             (dir_ / "master").string(), "--checkpoint-ms", "200"});
  ASSERT_TRUE(subscribed()) << log("master");
  Child a = start("a", {"run", (root_ / "data_a").string(), "-o", (dir_ / "a").string(), "-q",
                        "--publish", tls, "--cafile", d + "/ca.pem", "--robot-id", "a"});
  // Without TLS the same port takes nothing.
  Child plain = robot(broker, "plain", "data_b", {"--publish-wait-s", "1"});
  EXPECT_EQ(a.wait(), 0) << log("a");
  EXPECT_EQ(plain.wait(), 0) << log("plain");
  ASSERT_TRUE(wait_until([&] { return master_has("a", 30); })) << log("master");
  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  expect_same_cd("a");
  EXPECT_EQ(json_file(dir_ / "plain" / "summary.json")["publish"]["acknowledged"], 0);
  EXPECT_FALSE(fs::exists(dir_ / "master" / "robots" / "plain"));
  broker.stop();
}

// `master --serve`: what the viewer's page reads. /api/robots lists each robot with its layer
// (robots/ID/map.cd and its fleet pose), the event stream carries every frame as written (its
// .cd text), tagged with its robot and its index in that robot's map.cd, and SIGTERM ends the
// stream and the server after everything was written.
TEST_F(FleetE2E, MasterServeListsTheRobotsAndStreamsTheirFramesAsWritten) {
  Broker broker(dir_ / "broker", "allow_anonymous true\n");
  broker.start();
  const int http_port = free_port();
  Child m = master(broker, {"--serve", "--port", std::to_string(http_port)});
  ASSERT_TRUE(subscribed()) << log("master");
  ASSERT_TRUE(wait_until([&] { return port_open(http_port); }, 10)) << log("master");
  EXPECT_NE(log("master").find("live map at http://127.0.0.1:" + std::to_string(http_port) + "/"),
            std::string::npos) << log("master");
  httplib::Client http("127.0.0.1", http_port);
  http.set_read_timeout(10, 0);
  auto info = http.Get("/api/info");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->body, "{\"live\":true,\"run\":\"master\",\"master\":true}");

  // A page's stream, open while the robots map.
  std::vector<viewer::SseEvent> events;
  std::thread page([&] {
    httplib::Client c("127.0.0.1", http_port);
    c.set_read_timeout(60, 0);
    std::string text;
    c.Get("/live/events?from=0", [&](const char* data, std::size_t n) {
      text.append(data, n);
      events = viewer::parse_sse(text);
      return events.empty() || events.back().event != "end";
    });
  });
  // An assertion below that returns early must not leave the thread running: the master goes
  // first (its stream then ends), then the thread is joined.
  struct JoinPage {
    std::thread& page;
    Child& master;
    ~JoinPage() {
      if (!page.joinable()) return;
      master.stop(SIGKILL);
      page.join();
    }
  } join_page{page, m};
  Child a = robot(broker, "a", "data_a", {"--realtime"});
  Child c = robot(broker, "c", "data_a", {"--realtime", "--fleet-pose", "3000,-2000,90"});
  // While they map, the list grows: a robot appears once its first frame is written.
  ASSERT_TRUE(wait_until([&] {
    auto r = http.Get("/api/robots");
    if (!r || r->status != 200) return false;
    const auto j = nlohmann::json::parse(r->body, nullptr, false);
    return j.is_object() && j["robots"].size() == 2 && j["robots"][0]["frames"].get<long>() > 0 &&
           j["robots"][0]["frames"].get<long>() < 30;
  }, 20)) << "no robot listed while it mapped: " << log("master");
  EXPECT_EQ(a.wait(), 0) << log("a");
  EXPECT_EQ(c.wait(), 0) << log("c");
  ASSERT_TRUE(wait_until([&] { return master_has("a", 30) && master_has("c", 30); })) << log("master");
  ASSERT_TRUE(wait_until([&] {
    auto r = http.Get("/api/robots");
    return r && nlohmann::json::parse(r->body)["map_version"].get<long>() > 0;
  }, 10));
  auto list = http.Get("/api/robots");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->get_header_value("Content-Type"), "application/json");
  const auto robots = nlohmann::json::parse(list->body);
  EXPECT_EQ(robots["resolution_mm"], 100);
  EXPECT_EQ(robots["live_next_seq"], 60);
  ASSERT_EQ(robots["robots"].size(), 2u) << robots;
  EXPECT_EQ(robots["robots"][0], nlohmann::json::parse(
      R"({"id":"a","cd":"robots/a/map.cd","frames":30,"fleet_pose":{"x_mm":0,"y_mm":0,"theta_deg":0}})"));
  EXPECT_EQ(robots["robots"][1], nlohmann::json::parse(
      R"({"id":"c","cd":"robots/c/map.cd","frames":30,"fleet_pose":{"x_mm":3000,"y_mm":-2000,"theta_deg":90}})"));
  // Each layer's file and the master map are the folder's files, and nothing outside it.
  auto cd = http.Get("/run/robots/c/map.cd");
  ASSERT_TRUE(cd);
  EXPECT_EQ(cd->body, text_of(dir_ / "master" / "robots" / "c" / "map.cd"));
  for (const char* file : {"/run/map.yaml", "/run/map.pgm", "/run/map.png", "/run/master.json"}) {
    auto r = http.Get(file);
    ASSERT_TRUE(r) << file;
    EXPECT_EQ(r->status, 200) << file;
  }
  auto out = http.Get("/run/..%2fmaster.log");
  ASSERT_TRUE(out);
  EXPECT_EQ(out->status, 404);

  EXPECT_EQ(m.stop(SIGTERM), 0) << log("master");
  page.join();  // the stream ended: the server closed it
  EXPECT_FALSE(port_open(http_port)) << "the server outlived the master";
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().event, "hello");
  EXPECT_EQ(events.back().event, "end");
  EXPECT_EQ(events.back().data, "{\"frames\":60}");
  // Every frame once, in each robot's order: `#robot ID N`, then the bytes its robots/ID/map.cd
  // holds for it, so that a robot's events joined are that file after its header line.
  for (const std::string id : {"a", "c"}) {
    const std::string head = "#robot " + id + " ";
    std::string joined;
    long next = 0;
    for (const viewer::SseEvent& e : events) {
      if (e.event != "frame") continue;
      const std::string data = e.data + "\n";  // the line end a browser's EventSource drops
      if (!data.starts_with(head)) continue;
      const std::size_t nl = data.find('\n');
      ASSERT_EQ(data.substr(head.size(), nl - head.size()), std::to_string(next)) << id;
      joined += data.substr(nl + 1);
      ++next;
    }
    EXPECT_EQ(next, 30) << id;
    const std::string file = text_of(dir_ / "master" / "robots" / id / "map.cd");
    EXPECT_EQ(joined, file.substr(file.find('\n') + 1)) << id;
  }
  expect_same_cd("a");
  expect_same_cd("c");
  broker.stop();
}

}  // namespace
}  // namespace stereomap
