// `stereomap fleet-sim N RUN --broker URL`: N robots replaying one run's map.cd at a frame
// rate, each with its own publisher (its own connection and libmosquitto thread), as N robots
// running `run --publish` would: the load harness of docs/performance.md ("Fleet"). Robot i is
// `PREFIX` + i (three digits), at fleet pose (i · spacing, 0, 0); robots are staggered evenly
// within each frame period, as unsynchronised cameras are.

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "apps/stereomap/command.h"
#include "apps/stereomap/fleet_cli.h"
#include "stereomap/fleet/publisher.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
extern "C" void on_fleet_sim_stop(int) { g_stop.store(true); }

struct FleetSimArgs {
  int robots = 1;
  std::string run;
  BrokerArgs broker;
  double rate_hz = 10;
  long frames = 0;
  std::string prefix = "sim";
  double spacing_mm = 20000;
  std::size_t queue_frames = 3000;
  double wait_s = 30;
};

Status run_fleet_sim(const FleetSimArgs& a) {
  fs::path cd_path = a.run;
  std::error_code ec;
  if (fs::is_directory(cd_path, ec)) cd_path /= "map.cd";
  auto cd = io::read_plane_data(cd_path);
  if (!cd) return cd.status();
  if (cd->frames.empty()) return Status::error(cd_path.string() + ": no frames to replay");
  const std::size_t frames =
      a.frames > 0 ? std::min(cd->frames.size(), static_cast<std::size_t>(a.frames)) : cd->frames.size();
  auto client = client_options(a.broker, "--broker");
  if (!client) return client.status();

  std::vector<std::unique_ptr<fleet::FramePublisher>> robots;
  for (int i = 0; i < a.robots; ++i) {
    char id[64];
    std::snprintf(id, sizeof id, "%s%03d", a.prefix.c_str(), i);
    fleet::RobotInfo info;
    info.robot_id = id;
    info.resolution_mm = cd->resolution_mm;
    info.fleet_pose = {i * a.spacing_mm, 0, 0};
    fleet::PublisherOptions po;
    po.client = *client;
    po.queue_frames = a.queue_frames;
    auto p = fleet::FramePublisher::start(po, info);
    if (!p) return p.status();
    robots.push_back(std::move(*p));
  }
  struct sigaction sa {};
  sa.sa_handler = on_fleet_sim_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // Frame k of robot i is due at start + (k + i/N) / rate; each payload is encoded when due,
  // so that sent_us is the publish time.
  const auto start = Clock::now();
  const double period_s = 1.0 / a.rate_hz;
  double worst_late_ms = 0;
  std::size_t k = 0;
  for (; k < frames && !g_stop.load(); ++k) {
    for (int i = 0; i < a.robots && !g_stop.load(); ++i) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                   (static_cast<double>(k) + static_cast<double>(i) / a.robots) * period_s));
      const auto now = Clock::now();
      if (now < due) {
        std::this_thread::sleep_until(due);
      } else {
        worst_late_ms = std::max(worst_late_ms, std::chrono::duration<double, std::milli>(now - due).count());
      }
      fleet::FrameMessage m;
      m.seq = static_cast<std::int64_t>(k);
      m.resolution_mm = cd->resolution_mm;
      m.sent_us = fleet::now_us();
      m.frame = cd->frames[k];
      robots[static_cast<std::size_t>(i)]->publish(m.seq, fleet::encode_frame(m));
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  // Each publisher waits for its own acknowledgements; they come in parallel, so the total wait
  // is bounded by the first robot's timeout, not N of them.
  const auto deadline = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.wait_s * 1000));
  long published = 0, acknowledged = 0, dropped = 0, unsent = 0, offline = 0;
  for (auto& r : robots) {
    const auto left = std::max(Clock::duration::zero(), deadline - Clock::now());
    const fleet::PublisherStats s =
        r->finish(std::chrono::duration_cast<std::chrono::milliseconds>(left));
    published += s.published;
    acknowledged += s.acknowledged;
    dropped += s.dropped;
    unsent += s.dropped + s.pending;
    offline += s.waited_offline;
  }
  std::printf("{\"robots\": %d, \"rate_hz\": %g, \"frames_per_robot\": %zu, \"seconds\": %.3f, "
              "\"published\": %ld, \"acknowledged\": %ld, \"waited_offline\": %ld, "
              "\"dropped_queue_full\": %ld, \"unsent\": %ld, \"worst_late_ms\": %.1f}\n",
              a.robots, a.rate_hz, k, seconds, published, acknowledged, offline, dropped, unsent,
              worst_late_ms);
  if (g_stop.load()) exit_code_for_success() = kExitInterrupted;
  return Status::ok();
}

const CommandSpec kFleetSim{
    "fleet-sim", "Load harness: N robots replaying a run's map.cd to an MQTT broker (docs/fleet.md)",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<FleetSimArgs>();
      // libmosquitto waits with select(), which takes descriptors below 1024 only, and each
      // robot holds three (measured: 341 of 600 connected): more robots, more processes.
      sub.add_option("robots", a->robots, "Number of robots, [1, 300] (more: several processes, "
                                          "each with its own --id-prefix)")
          ->required()
          ->check(CLI::Range(1, 300));
      sub.add_option("run", a->run, "A run output folder (its map.cd) or a .cd file")
          ->type_name("PATH")
          ->required();
      sub.add_option("--broker", a->broker.url, "mqtt://HOST:PORT")->type_name("URL")->required();
      sub.add_option("--rate-hz", a->rate_hz, "Frames per second per robot (default 10)")
          ->check(CLI::Range(0.01, 1000.0));
      sub.add_option("--frames", a->frames, "Frames per robot (default: all of map.cd)")
          ->check(CLI::Range(0L, 100000000L));
      sub.add_option("--id-prefix", a->prefix, "Robot ids are PREFIX000, PREFIX001, … (default sim)")
          ->type_name("PREFIX");
      sub.add_option("--spacing-mm", a->spacing_mm, "Fleet poses along x, this far apart (default 20000)");
      sub.add_option("--publish-queue", a->queue_frames, "Each robot's queue, frames (default 3000)")
          ->check(CLI::Range(1, 1000000));
      sub.add_option("--wait-s", a->wait_s, "At the end, wait up to this long for acknowledgements")
          ->check(CLI::Range(0.0, 3600.0));
      add_broker_credentials(sub, a->broker);
      return [a] { return run_fleet_sim(*a); };
    }};
STEREOMAP_REGISTER_COMMAND(kFleetSim);

}  // namespace
}  // namespace stereomap::cli
