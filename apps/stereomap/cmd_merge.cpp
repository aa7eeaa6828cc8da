// `stereomap merge A B C -o OUT`: combines maps made in the same world frame (the thesis's three
// corridor runs with the camera at 270, 0 and 90; several robots with known start poses) into
// one: occupancy and sonar maps by adding log-odds, detections by union. Inputs are run output
// folders or map.yaml files (README, "merge"; docs/formats.md#merge-inputs).

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "stereomap/io/map_merge.h"

namespace stereomap::cli {
namespace {

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string output;
  int png_pixels_per_cell = 4;
};

Status run_merge(const MergeArgs& args) {
  io::MapPngOptions png;
  png.pixels_per_cell = args.png_pixels_per_cell;
  if (Status st = io::validate(png); !st) {
    return Status::error("--png-scale = " + std::to_string(args.png_pixels_per_cell) +
                         ": must be in [1, 32]");
  }
  const std::vector<std::filesystem::path> inputs(args.inputs.begin(), args.inputs.end());
  auto merged = io::merge_maps(inputs);
  if (!merged) return merged.status();
  for (const std::string& note : merged->notes) {
    std::fprintf(stderr, "stereomap merge: note: %s\n", note.c_str());
  }
  STEREOMAP_RETURN_IF_ERROR(io::write_merged_maps(args.output, *merged, png));
  std::printf("merged %zu maps of %g mm cells into %s: map.pgm/.yaml (%d x %d cells)%s%s, map.png\n",
              inputs.size(), merged->occupancy->geometry().resolution_mm, args.output.c_str(),
              merged->box.width(), merged->box.height(),
              merged->detections ? ", detections.pgm/.yaml" : "",
              merged->sonar ? ", sonar.pgm/.yaml" : "");
  return Status::ok();
}

const CommandSpec kMerge{
    "merge",
    "Merge maps of the same world frame: log-odds add, detections by union",
    [](CLI::App& sub) -> Runner {
      auto args = std::make_shared<MergeArgs>();
      sub.add_option("inputs", args->inputs, "run output folders or map.yaml files")->type_name("PATH")
          ->required()
          ->expected(1, -1);
      sub.add_option("-o,--output", args->output, "output folder (created when missing)")->type_name("DIR")
          ->required();
      sub.add_option("--png-scale", args->png_pixels_per_cell, "map.png pixels per cell, 1..32")
          ->default_val(4);
      return [args] { return run_merge(*args); };
    }};

STEREOMAP_REGISTER_COMMAND(kMerge);

}  // namespace
}  // namespace stereomap::cli
