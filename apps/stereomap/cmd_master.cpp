// `stereomap master --broker mqtt://HOST:PORT -o DIR`: the fleet's master map. Subscribes to
// every robot's frames with a persistent session and keeps DIR (stereomap/fleet/master.h,
// docs/fleet.md) until SIGINT or SIGTERM, then writes everything received and exits 0.

#include <signal.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/stereomap/command.h"
#include "apps/stereomap/fleet_cli.h"
#include "stereomap/fleet/master.h"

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
  struct sigaction sa {};
  sa.sa_handler = on_master_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (!quiet) {
    std::fprintf(stderr, "stereomap master: %s -> %s (SIGINT or SIGTERM to stop)\n",
                 a.broker.url.c_str(), a.outdir.c_str());
  }
  return fleet::run_master(o, g_stop);
}

const CommandSpec kMaster{
    "master", "The fleet's master map: every robot's frames from an MQTT broker (docs/fleet.md)",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<MasterArgs>();
      sub.add_option("--broker", a->broker.url, "mqtt://HOST:PORT (or mqtts:// with --cafile)")
          ->required();
      sub.add_option("-o,--output", a->outdir, "Master folder (made if missing; a restart goes on)")
          ->required();
      sub.add_option("--client-id", a->client_id,
                     "The session's id at the broker (default stereomap-master): keep it to get "
                     "what was missed while down");
      sub.add_option("--resolution-mm", a->resolution_mm, "Cell size every robot must use (default 100)")
          ->check(CLI::Range(10.0, 1000.0));
      sub.add_option("--checkpoint-ms", a->checkpoint_ms,
                     "Rewrite the maps at most this often while frames come (default 2000)")
          ->check(CLI::Range(100, 3600000));
      sub.add_flag("-q,--quiet", a->quiet, "No notes on stderr");
      add_broker_credentials(sub, a->broker);
      return [a] { return run_master_command(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(kMaster);

}  // namespace
}  // namespace stereomap::cli
