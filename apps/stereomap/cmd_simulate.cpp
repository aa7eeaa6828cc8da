// `stereomap simulate`: renders a simulated run (stereo pairs, odometry, sonar, ground truth)
// into a data set folder. Usage and exit codes: README.md#simulate.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/stereomap/command.h"
#include "stereomap/core/progress.h"
#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/scene.h"
#include "stereomap/sim/simulate.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string scene = "corridor";
  std::string out;
  int frames = 0;
  std::uint64_t seed = 1;
  int width = 0, height = 0;
  double tilt_deg = NAN, yaw_deg = NAN, light_level = NAN, visible_range_mm = NAN;
  int supersample = 0;
  bool list = false, print_scene = false, force = false, no_sonar = false;
};

Expected<sim::Scene> load(const SimulateArgs& a) {
  const fs::path p = a.scene;
  if (p.extension() == ".json" || a.scene.find('/') != std::string::npos) {
    return sim::load_scene(p);
  }
  return sim::builtin_scene(a.scene);
}

Status run(const SimulateArgs& a) {
  if (a.list) {
    for (const auto& s : sim::builtin_scenes()) std::cout << s.name << "  " << s.summary << "\n";
    return Status::ok();
  }
  auto scene = load(a);
  if (!scene) return scene.status();
  sim::Scene& s = *scene;
  // Options on the command line override the scene file.
  if (a.width > 0) s.camera.width = a.width;
  if (a.height > 0) s.camera.height = a.height;
  if (!std::isnan(a.tilt_deg)) s.camera.tilt_deg = a.tilt_deg;
  if (!std::isnan(a.yaw_deg)) s.camera.mount_yaw_deg = a.yaw_deg;
  if (!std::isnan(a.light_level)) s.lighting.level = a.light_level;
  if (!std::isnan(a.visible_range_mm)) s.ground_truth.visible_range_mm = a.visible_range_mm;
  if (a.supersample > 0) s.camera.supersample = a.supersample;
  if (a.no_sonar) s.sonar.enabled = false;
  STEREOMAP_RETURN_IF_ERROR(sim::validate(s).with_context("--scene " + a.scene));
  if (a.print_scene) {
    std::cout << sim::scene_to_json(s);
    return Status::ok();
  }
  if (a.out.empty()) return Status::error("-o DIR is required");
  sim::SimulateOptions opt;
  opt.max_frames = a.frames;
  opt.seed = a.seed;
  opt.overwrite = a.force ? io::OverwriteMode::kOverwrite : io::OverwriteMode::kRefuse;
  std::unique_ptr<Progress> bar;
  auto stats = sim::simulate_dataset(s, opt, a.out, [&](int done, int total) {
    if (!bar) bar = std::make_unique<Progress>("simulate " + s.name, total);
    bar->update(done);
  });
  if (bar) bar->finish();
  if (!stats) return stats.status();
  std::printf("%s: %d frames, %.1f m driven, mean exposure %.1f ms at gain %.2f, %ld wall cells "
              "seen; wrote %s\n",
              s.name.c_str(), stats->frames, stats->path_length_mm / 1000.0,
              stats->mean_exposure_ms, stats->mean_gain, stats->visibility.cells_seen_occupied,
              a.out.c_str());
  return Status::ok();
}

const CommandSpec kSpec{
    "simulate", "Render a simulated run (stereo, odometry, sonar, ground truth) to a data set",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<SimulateArgs>();
      sub.add_option("--scene", a->scene,
                     "Built-in scene (corridor, lobby, classroom) or a scene .json file")->type_name("NAME|FILE")
          ->capture_default_str();
      sub.add_option("-o,--output,--out", a->out, "Output data set folder")->type_name("DIR");
      sub.add_option("--frames", a->frames, "At most this many frames (0 = the whole path)")
          ->check(CLI::NonNegativeNumber)
          ->capture_default_str();
      sub.add_option("--seed", a->seed, "Noise seed; the same seed gives the same bytes")
          ->capture_default_str();
      sub.add_option("--width", a->width, "Image width in pixels (keeps the sensor's width)")
          ->check(CLI::Range(16, 4096));
      sub.add_option("--height", a->height, "Image height in pixels")->check(CLI::Range(16, 4096));
      sub.add_option("--tilt-deg", a->tilt_deg, "Camera tilt, degrees up")->check(CLI::Range(-45.0, 45.0));
      sub.add_option("--mount-yaw-deg", a->yaw_deg, "Camera yaw on the robot: 0 forward, 90 left, 270 right");
      sub.add_option("--supersample", a->supersample, "Rays per pixel side (n x n)")->check(CLI::Range(2, 8));
      sub.add_option("--light-level", a->light_level, "Multiply every light by this")->check(CLI::Range(0.0, 100.0));
      sub.add_option("--visible-range-mm", a->visible_range_mm,
                     "gt/visible keeps what the camera saw within this range");
      sub.add_flag("--no-sonar", a->no_sonar, "Do not simulate the sonar ring");
      sub.add_flag("--force", a->force, "Overwrite a data set already in the output folder");
      sub.add_flag("--list", a->list, "List the built-in scenes and exit");
      sub.add_flag("--print-scene", a->print_scene,
                   "Print the scene (after the options above) as JSON and exit");
      return [a] { return run(*a); };
    }};

STEREOMAP_REGISTER_COMMAND(kSpec);

}  // namespace
}  // namespace stereomap::cli
