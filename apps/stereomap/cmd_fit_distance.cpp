// `stereomap fit-distance SAMPLES.csv`: fits the pinhole distance model Z = f·B / (d + d0) to
// measured (disparity, distance) pairs and prints the parameters and a per-level table with
// residuals: how the thesis built its Table 3.3, by moving an object away step by step.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "stereomap/io/distance_samples.h"
#include "stereomap/mapping/distance.h"

namespace stereomap::cli {
namespace {

enum class DistanceUnit { kMm, kM, kFt, kIn };

double mm_per(DistanceUnit u) {
  switch (u) {
    case DistanceUnit::kMm: return 1.0;
    case DistanceUnit::kM: return 1000.0;
    case DistanceUnit::kFt: return 304.8;
    case DistanceUnit::kIn: return 25.4;
  }
  return 1.0;
}

struct FitArgs {
  std::string samples;
  std::string unit = "mm";
};

DistanceUnit unit_of(const std::string& name) {
  if (name == "m") return DistanceUnit::kM;
  if (name == "ft") return DistanceUnit::kFt;
  if (name == "in") return DistanceUnit::kIn;
  return DistanceUnit::kMm;
}

Status run_fit(const FitArgs& args) {
  auto samples = io::read_distance_samples(args.samples, mm_per(unit_of(args.unit)));
  if (!samples) return samples.status();
  auto fit = mapping::fit_distance(*samples);
  if (!fit) return fit.status().with_context(args.samples);
  std::printf("%zu samples from %s\n", samples->size(), args.samples.c_str());
  std::printf("fit (least squares on 1/Z): Z = f*B / (d + d0)\n");
  std::printf("  focal_baseline_px_mm: %.1f\n", fit->focal_baseline_px_mm);
  std::printf("  disparity_offset_px: %.3f\n", fit->disparity_offset_px);
  std::printf("residuals (measured - model): rms %.1f mm, max |r| %.1f mm\n",
              fit->rms_residual_mm, fit->max_abs_residual_mm);
  std::printf("%5s %7s %12s %10s %12s\n", "level", "samples", "measured_mm", "model_mm",
              "residual_mm");
  for (const mapping::DistanceFitLevel& row : fit->levels) {
    std::printf("%5d %7d %12.1f %10.1f %12.1f\n", row.level, row.samples, row.measured_mean_mm,
                row.model_mm, row.residual_mm);
  }
  return Status::ok();
}

const CommandSpec kFitDistance{
    "fit-distance",
    "Fit the distance model Z = f*B/(d + d0) to measured (disparity, distance) pairs",
    [](CLI::App& sub) -> Runner {
      auto args = std::make_shared<FitArgs>();
      sub.add_option("samples", args->samples,
                     "CSV of 'disparity_px, distance' pairs (header line and '#' comments "
                     "allowed; docs/formats.md#csv-files)")->type_name("FILE")
          ->required();
      sub.add_option("--unit", args->unit, "unit of the distance column: mm, m, ft or in")
          ->check(CLI::IsMember({"mm", "m", "ft", "in"}))
          ->default_val("mm");
      return [args] { return run_fit(*args); };
    }};

STEREOMAP_REGISTER_COMMAND(kFitDistance);

}  // namespace
}  // namespace stereomap::cli
