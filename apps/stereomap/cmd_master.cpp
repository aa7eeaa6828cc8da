// `stereomap master --broker mqtt://HOST:PORT -o DIR [--serve]`: the fleet's master map.
// Subscribes to every robot's frames with a persistent session and keeps DIR
// (stereomap/fleet/master.h, docs/fleet.md) until SIGINT or SIGTERM, then writes everything
// received and exits 0. With --serve, the viewer shows DIR live: the master map and a layer per
// robot (docs/viewer.md, "Fleet master").

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "apps/stereomap/command.h"
#include "apps/stereomap/fleet_cli.h"
#include "stereomap/fleet/master.h"
#include "stereomap/viewer/live_channel.h"
#include "stereomap/viewer/robot_layers.h"
#include "stereomap/viewer/server.h"
#include "stereomap/viewer/url_paths.h"

namespace stereomap::cli {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_master_stop(int) { g_stop.store(true); }

struct MasterArgs {
  BrokerArgs broker;
  std::string outdir;
  std::string client_id = "stereomap-master";
  double resolution_mm = 100;
  int checkpoint_ms = 2000;
  bool quiet = false;
  bool serve = false;
  int port = 8080;
  std::string bind = "127.0.0.1";
};

Status run_master_command(const MasterArgs& a) {
  auto client = client_options(a.broker, "--broker");
  if (!client) return client.status();
  fleet::MasterOptions o;
  o.client = *client;
  o.client.client_id = a.client_id;
  o.map.outdir = a.outdir;
  o.map.resolution_mm = a.resolution_mm;
  o.checkpoint_ms = a.checkpoint_ms;
  const bool quiet = a.quiet;
  o.map.on_note = [quiet](const std::string& line) {
    if (!quiet) std::fprintf(stderr, "stereomap master: %s\n", line.c_str());
  };

  // --serve: the viewer on DIR, as `run --serve` serves a run; every robot's frames go through
  // one live channel, each tagged with its robot and its index in robots/ID/map.cd.
  std::shared_ptr<viewer::LiveChannel> live;
  std::unique_ptr<viewer::Server> server;
  if (a.serve) {
    std::error_code ec;
    std::filesystem::create_directories(a.outdir, ec);
    if (ec) return Status::error(a.outdir + ": cannot create the master folder: " + ec.message());
    viewer::LiveChannelOptions lo;
    lo.resolution_mm = static_cast<int>(a.resolution_mm);
    // A fleet's frames come many times faster than one run's: a ring of a minute of 100 robots
    // at 10 Hz, so that a page reading the robots' map.cd files is not told to start over.
    lo.max_buffered_frames = 65536;
    lo.max_buffered_bytes = std::size_t{64} << 20;
    auto ch = viewer::LiveChannel::create(lo);
    if (!ch) return ch.status();
    live = *ch;
    auto robots = std::make_shared<viewer::RobotLayers>(a.resolution_mm);
    // The layers before the frame: a page that lists the robots knows every robot of the
    // frames pushed before it asked.
    o.map.on_robot = [live, robots](const std::string& id, const fleet::RobotRecord& r,
                                    const io::CdFrame* frame) {
      robots->update(id, r.frames,
                     r.info ? std::optional<Pose2D>(r.info->fleet_pose) : std::nullopt);
      if (frame == nullptr) return;
      // The text robots/ID/map.cd was just appended: the records (robots publish no #free line).
      live->push_robot_frame({id, r.frames - 1}, *frame);
    };
    o.on_checkpoint = [robots] { robots->map_written(); };
    viewer::ServerOptions so;
    so.outdir = a.outdir;
    so.port = a.port;
    so.bind_address = a.bind;
    if (!viewer::is_loopback_address(a.bind)) {
      std::fprintf(stderr, "stereomap master: warning: --bind %s serves the map to other machines "
                   "on the network\n", a.bind.c_str());
    }
    auto s = viewer::Server::start(so, live, robots);
    if (!s) return s.status();
    server = std::move(*s);
    std::fprintf(stderr, "stereomap master: live map at %s\n", server->url().c_str());
  }

  struct sigaction sa {};
  sa.sa_handler = on_master_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (!quiet) {
    std::fprintf(stderr, "stereomap master: %s -> %s (SIGINT or SIGTERM to stop)\n",
                 a.broker.url.c_str(), a.outdir.c_str());
  }
  Status st = fleet::run_master(o, g_stop);
  // Everything received is written (run_master's last checkpoint): pages are told, then the
  // server stops.
  if (live) {
    live->close();
    live->wait_for_streams(std::chrono::seconds(1));
  }
  if (server) server->stop();
  return st;
}

const CommandSpec kMaster{
    "master", "The fleet's master map: every robot's frames from an MQTT broker (docs/fleet.md)",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<MasterArgs>();
      sub.add_option("--broker", a->broker.url, "mqtt://HOST:PORT (or mqtts:// with --cafile)")
          ->type_name("URL")
          ->required();
      sub.add_option("-o,--output", a->outdir, "Master folder (made if missing; a restart goes on)")
          ->type_name("DIR")
          ->required();
      sub.add_option("--client-id", a->client_id,
                     "The session's id at the broker (default stereomap-master): keep it to get "
                     "what was missed while down")
          ->type_name("ID");
      sub.add_option("--resolution-mm", a->resolution_mm, "Cell size every robot must use (default 100)")
          ->check(CLI::Range(10.0, 1000.0));
      sub.add_option("--checkpoint-ms", a->checkpoint_ms,
                     "Rewrite the maps at most this often while frames come (default 2000)")
          ->check(CLI::Range(100, 3600000));
      sub.add_flag("-q,--quiet", a->quiet, "No notes on stderr");
      CLI::Option* serve = sub.add_flag("--serve", a->serve,
                                        "Serve the live viewer: the master map and a layer per robot");
      // Without --serve nothing listens: a port or an address given alone is a mistake to say.
      sub.add_option("--port", a->port, "Port for --serve (default 8080; 0 = any free)")
          ->check(CLI::Range(0, 65535))
          ->needs(serve);
      sub.add_option("--bind", a->bind, "Address for --serve (default 127.0.0.1)")
          ->type_name("ADDRESS")
          ->needs(serve);
      add_broker_credentials(sub, a->broker);
      return [a] { return run_master_command(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(kMaster);

}  // namespace
}  // namespace stereomap::cli
