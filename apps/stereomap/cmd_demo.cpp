// `stereomap demo`: the README's main job. Simulates the built-in corridor (the thesis's first
// experiment), maps it with the default preset, writes everything to ./stereomap-demo/, prints
// the summary and where to look.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "apps/stereomap/command.h"
#include "apps/stereomap/run_report.h"
#include "stereomap/core/progress.h"
#include "stereomap/pipeline/inputs.h"
#include "stereomap/pipeline/runner.h"
#include "stereomap/sim/builtin_scenes.h"
#include "stereomap/sim/simulate.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;

Status run_demo() {
  const fs::path root = "stereomap-demo";
  const fs::path data = root / "data";
  const fs::path run_dir = root / "run";
  auto scene = sim::builtin_scene("corridor");
  if (!scene) return scene.status();

  std::printf("simulating the built-in corridor into %s ...\n", data.string().c_str());
  std::fflush(stdout);
  sim::SimulateOptions sim_options;
  sim_options.overwrite = io::OverwriteMode::kOverwrite;
  {
    Progress progress("simulate", 0, stderr);
    auto stats = sim::simulate_dataset(*scene, sim_options, data, [&](int done, int) {
      progress.update(done);
    });
    progress.finish();
    if (!stats) return stats.status();
    std::printf("  %d frames, %.1f m driven\n", stats->frames, stats->path_length_mm / 1000.0);
  }

  auto config = pipeline::preset("default");
  if (!config) return config.status();
  pipeline::InputSpec spec;
  spec.paths = {data.string()};
  auto input = pipeline::open_input(spec, *config);
  if (!input) return input.status();
  auto pipe = pipeline::Pipeline::create(*config, input->rig, input->mount);
  if (!pipe) return pipe.status();
  pipeline::RunOptions options;
  options.outdir = run_dir;
  options.ground_truth = input->ground_truth;
  options.sonar_ring = input->sonar_ring;
  options.input_name = input->name;
  std::printf("mapping it with the default preset into %s ...\n", run_dir.string().c_str());
  std::fflush(stdout);
  auto summary = pipeline::run(*pipe, *input->source, options);
  if (!summary) return summary.status();
  print_summary(*summary, run_dir.string());
  std::printf("\nlook at:\n"
              "  %s/map.png                  the map (thesis style: path blue, detections black)\n"
              "  stereomap view %s        the map in a browser, frame by frame\n"
              "  stereomap eval %s --gt %s   the map against the ground truth\n",
              run_dir.string().c_str(), run_dir.string().c_str(), run_dir.string().c_str(),
              data.string().c_str());
  return Status::ok();
}

const CommandSpec kDemo{"demo",
                        "Simulate the built-in corridor and map it into ./stereomap-demo/",
                        [](CLI::App&) -> Runner { return [] { return run_demo(); }; }};
STEREOMAP_REGISTER_COMMAND(kDemo);

}  // namespace
}  // namespace stereomap::cli
