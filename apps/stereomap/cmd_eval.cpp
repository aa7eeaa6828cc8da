// `stereomap eval OUTDIR --gt GT [--json]`: how good a run's maps are against the simulator's
// ground truth, and, when the run had sonar, the thesis's detection rate of vision against sonar.
// Every map of the run folder is scored side by side: map.pgm (the overlay), detections.pgm (the
// cells hit at least once) and sonar.pgm. Definitions: docs/accuracy.md, "Map metrics".

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "stereomap/io/eval_inputs.h"
#include "stereomap/mapping/map_metrics.h"

namespace stereomap::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct EvalArgs {
  std::string outdir;
  std::string gt;
  bool json = false;
};

// One scored layer of the run folder.
struct Layer {
  std::string key;      // JSON key: map, detections, sonar
  std::string file;     // the PGM
  std::string content;  // what its occupied cells are
  bool has_free_space;  // detections carry no free cells by format
  mapping::MapScores scores;
  std::optional<mapping::DetectionRate> rate;  // against sonar, for the vision layers
};

json number(double v) { return std::isnan(v) ? json() : json(v); }

const char* state_name(mapping::DoorwayState s) {
  switch (s) {
    case mapping::DoorwayState::kOpen:
      return "open";
    case mapping::DoorwayState::kClosed:
      return "closed";
    case mapping::DoorwayState::kNotEvaluable:
      return "not evaluable";
    case mapping::DoorwayState::kUnseen:
      return "unseen";
  }
  return "?";
}

json score_json(const mapping::OccupiedScore& s) {
  return {{"precision", number(s.precision)},
          {"recall", number(s.recall)},
          {"f1", number(s.f1)},
          {"correct_detections", s.correct_detections},
          {"recalled_truth", s.recalled_truth}};
}

json layer_json(const Layer& l, bool has_doorways) {
  const mapping::MapScores& s = l.scores;
  json j;
  j["file"] = l.file;
  j["content"] = l.content;
  j["occupied_cells"] = s.detected_cells;
  j["exact"] = score_json(s.exact);
  j["within_one_cell"] = score_json(s.within_one_cell);
  j["distance_mm"] = {{"mean", number(s.distance.mean_mm)},
                      {"p95", number(s.distance.p95_mm)},
                      {"max", number(s.distance.max_mm)}};
  j["false_positives"] = {{"total", s.false_positives.total},
                          {"free_floor_band", s.false_positives.free_floor_band},
                          {"free_near_obstacle", s.false_positives.free_near_obstacle},
                          {"outside_near_obstacle", s.false_positives.outside_near_obstacle},
                          {"outside_far", s.false_positives.outside_far}};
  if (l.has_free_space) {
    const mapping::FreeSpaceScore& f = s.free_space;
    j["free_space"] = {{"run_free_cells", f.run_free},
                       {"true_free_cells", f.true_free},
                       {"both", f.both},
                       {"on_obstacles", f.on_obstacles},
                       {"iou", number(f.iou)},
                       {"precision", number(f.precision)}};
  } else {
    j["free_space"] = nullptr;
  }
  if (has_doorways) {
    json each = json::array();
    for (const mapping::DoorwayResult& d : s.doorways) {
      each.push_back({{"wall", d.doorway.wall},
                      {"x0_mm", d.doorway.a_mm.x},
                      {"y0_mm", d.doorway.a_mm.y},
                      {"x1_mm", d.doorway.b_mm.x},
                      {"y1_mm", d.doorway.b_mm.y},
                      {"cells", d.cells},
                      {"occupied_cells", d.occupied_cells},
                      {"free_cells", d.free_cells},
                      {"seen_cells", d.seen_cells},
                      {"state", state_name(d.state)}});
    }
    j["doorways"] = {{"open", s.doorways_open},
                     {"evaluated", s.doorways_evaluated},
                     {"unseen", s.doorways_unseen},
                     {"total", static_cast<long>(s.doorways.size())},
                     {"each", each}};
  } else {
    j["doorways"] = nullptr;
  }
  return j;
}

json rate_json(const mapping::DetectionRate& r) {
  return {{"sonar_cells", r.sonar_cells},
          {"marked_exact", r.marked_exact},
          {"marked_within_one_cell", r.marked_within_one_cell},
          {"exact", number(r.exact)},
          {"within_one_cell", number(r.within_one_cell)}};
}

// Table cells: rates in %, "-" where a value is undefined or does not apply.
std::string percent(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * v);
  return buf;
}
std::string millimetres(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f mm", v);
  return buf;
}
std::string count(long v) { return std::to_string(v); }

void print_row(const std::string& label, const std::vector<std::string>& cells) {
  std::printf("  %-40s", label.c_str());
  for (const std::string& c : cells) std::printf(" %15s", c.c_str());
  std::printf("\n");
}

template <typename F>
void row(const std::string& label, const std::vector<Layer>& layers, F&& cell) {
  std::vector<std::string> cells;
  for (const Layer& l : layers) cells.push_back(cell(l));
  print_row(label, cells);
}

void print_table(const EvalArgs& a, const io::GroundTruthInput& gt,
                 const std::vector<Layer>& layers) {
  const mapping::MapScores& first = layers.front().scores;
  std::printf("%s against the ground truth in %s (%g mm cells)\n", a.outdir.c_str(),
              gt.dir.string().c_str(), gt.maps.full.resolution_mm);
  std::printf("ground truth: %ld occupied cells, %ld of them seen by the camera; %ld free cells",
              first.true_occupied_cells, first.visible_occupied_cells, first.free_space.true_free);
  if (gt.has_doorways) std::printf("; %zu doorways", gt.maps.doorways.size());
  std::printf("\n\n");
  std::vector<std::string> files, contents;
  for (const Layer& l : layers) {
    files.push_back(fs::path(l.file).filename().string());
    contents.push_back("(" + l.content.substr(0, l.content.find(':')) + ")");
  }
  print_row("", files);
  print_row("", contents);
  row("occupied cells", layers, [](const Layer& l) { return count(l.scores.detected_cells); });
  row("precision, exact", layers, [](const Layer& l) { return percent(l.scores.exact.precision); });
  row("precision, within 1 cell", layers,
      [](const Layer& l) { return percent(l.scores.within_one_cell.precision); });
  row("recall of seen cells, exact", layers,
      [](const Layer& l) { return percent(l.scores.exact.recall); });
  row("recall of seen cells, within 1 cell", layers,
      [](const Layer& l) { return percent(l.scores.within_one_cell.recall); });
  row("F1, exact", layers, [](const Layer& l) { return percent(l.scores.exact.f1); });
  row("F1, within 1 cell", layers,
      [](const Layer& l) { return percent(l.scores.within_one_cell.f1); });
  row("distance to true obstacle, mean", layers,
      [](const Layer& l) { return millimetres(l.scores.distance.mean_mm); });
  row("distance to true obstacle, p95", layers,
      [](const Layer& l) { return millimetres(l.scores.distance.p95_mm); });
  row("false positives, floor band", layers,
      [](const Layer& l) { return count(l.scores.false_positives.free_floor_band); });
  row("false positives, free, next to obstacle", layers,
      [](const Layer& l) { return count(l.scores.false_positives.free_near_obstacle); });
  row("false positives, not free, next to obst.", layers,
      [](const Layer& l) { return count(l.scores.false_positives.outside_near_obstacle); });
  row("false positives, not free, far", layers,
      [](const Layer& l) { return count(l.scores.false_positives.outside_far); });
  row("free cells", layers, [](const Layer& l) {
    return l.has_free_space ? count(l.scores.free_space.run_free) : std::string("-");
  });
  row("free-space IoU", layers, [](const Layer& l) {
    return l.has_free_space ? percent(l.scores.free_space.iou) : std::string("-");
  });
  row("free cells truly free", layers, [](const Layer& l) {
    return l.has_free_space ? percent(l.scores.free_space.precision) : std::string("-");
  });
  row("free cells on true obstacles", layers, [](const Layer& l) {
    return l.has_free_space ? count(l.scores.free_space.on_obstacles) : std::string("-");
  });
  if (gt.has_doorways) {
    row("doorways open", layers, [](const Layer& l) {
      return count(l.scores.doorways_open) + " / " + count(l.scores.doorways_evaluated) +
             (l.scores.doorways_unseen > 0
                  ? " (" + count(l.scores.doorways_unseen) + " unseen)"
                  : std::string());
    });
  }
  const bool sonar = layers.back().key == "sonar";
  if (sonar) {
    row("detection rate vs sonar, exact", layers,
        [](const Layer& l) { return l.rate ? percent(l.rate->exact) : std::string("-"); });
    row("detection rate vs sonar, within 1 cell", layers, [](const Layer& l) {
      return l.rate ? percent(l.rate->within_one_cell) : std::string("-");
    });
  }
  if (gt.has_doorways && !gt.maps.doorways.empty()) {
    std::printf("\ndoorways (cells of the opening; state per map)\n");
    for (std::size_t k = 0; k < gt.maps.doorways.size(); ++k) {
      const mapping::Doorway& d = gt.maps.doorways[k];
      std::printf("  wall %d (%.0f, %.0f)-(%.0f, %.0f) mm, %d cells:", d.wall, d.a_mm.x, d.a_mm.y,
                  d.b_mm.x, d.b_mm.y, first.doorways[k].cells);
      for (const Layer& l : layers) {
        const mapping::DoorwayResult& r = l.scores.doorways[k];
        std::printf("  %s %s", fs::path(l.file).filename().string().c_str(), state_name(r.state));
        if (r.state == mapping::DoorwayState::kClosed) {
          std::printf(" (%d occupied)", r.occupied_cells);
        } else if (r.state == mapping::DoorwayState::kOpen && r.free_cells == 0) {
          std::printf(" (unseen)");
        }
      }
      std::printf("\n");
    }
  }
}

// What map.pgm holds depends on the run's settings: the overlay, or the detections when the run
// kept none (the thesis presets).
std::string map_content(const fs::path& outdir) {
  const std::string overlay = "overlay: p(occupied) > occupied_thresh";
  std::ifstream in(outdir / "summary.json");
  if (!in) return overlay;
  const json s = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (s.is_discarded()) return overlay;
  const json* enabled = nullptr;
  if (s.contains("settings") && s["settings"].contains("overlay") &&
      s["settings"]["overlay"].contains("enabled")) {
    enabled = &s["settings"]["overlay"]["enabled"];
  }
  if (enabled != nullptr && enabled->is_boolean() && !enabled->get<bool>()) {
    return "detections: no overlay in this run, cells hit at least once";
  }
  return overlay;
}

Status run_eval(const EvalArgs& a) {
  const fs::path outdir = a.outdir;
  fs::path gt_path = a.gt;
  std::error_code ec;
  auto run = io::read_run_maps(outdir);
  if (!run) return run.status();
  if (gt_path.empty()) {
    // `run` copies a simulated data set's gt/ into its folder.
    if (!fs::exists(outdir / "gt" / "map.yaml", ec)) {
      return Status::error("--gt is required: " + (outdir / "gt" / "map.yaml").string() +
                           " does not exist");
    }
    gt_path = outdir / "gt";
  }
  auto gt = io::read_ground_truth(gt_path);
  if (!gt) return gt.status();

  std::vector<Layer> layers;
  layers.push_back({"map", (outdir / "map.pgm").string(), map_content(outdir), true, {}, {}});
  layers.push_back({"detections",
                    (outdir / "detections.pgm").string(),
                    "detections: cells hit at least once",
                    false,
                    {},
                    {}});
  if (run->sonar) {
    layers.push_back({"sonar",
                      (outdir / "sonar.pgm").string(),
                      "sonar: certainty grid, p(occupied) > occupied_thresh",
                      true,
                      {},
                      {}});
  }
  const mapping::CellMap* maps[3] = {&run->map, &run->detections,
                                     run->sonar ? &*run->sonar : nullptr};
  for (std::size_t k = 0; k < layers.size(); ++k) {
    auto s = mapping::evaluate_map(*maps[k], gt->maps);
    if (!s) return s.status();
    layers[k].scores = std::move(*s);
    if (run->sonar && layers[k].key != "sonar") {
      auto r = mapping::detection_rate(*maps[k], *run->sonar);
      if (!r) return r.status();
      layers[k].rate = *r;
    }
  }

  if (!a.json) {
    print_table(a, *gt, layers);
    return Status::ok();
  }
  const mapping::MapScores& first = layers.front().scores;
  json j;
  j["run"] = a.outdir;
  j["ground_truth"] = gt->dir.string();
  j["resolution_mm"] = gt->maps.full.resolution_mm;
  j["truth"] = {{"occupied_cells", first.true_occupied_cells},
                {"visible_occupied_cells", first.visible_occupied_cells},
                {"free_cells", first.free_space.true_free},
                {"doorways", gt->has_doorways ? json(gt->maps.doorways.size()) : json()}};
  json maps_json;
  for (const Layer& l : layers) maps_json[l.key] = layer_json(l, gt->has_doorways);
  j["maps"] = maps_json;
  if (run->sonar) {
    j["detection_rate"] = {{"map", rate_json(*layers[0].rate)},
                           {"detections", rate_json(*layers[1].rate)}};
  } else {
    j["detection_rate"] = nullptr;
  }
  std::cout << j.dump(2) << "\n";
  return Status::ok();
}

const CommandSpec kSpec{
    "eval",
    "Score a run's maps against ground truth (precision, recall, F1, distances, free space, "
    "doorways) and vision against sonar",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<EvalArgs>();
      sub.add_option("OUTDIR", a->outdir, "run output folder (map, detections, optional sonar)")->type_name("DIR")
          ->required();
      sub.add_option("--gt", a->gt,
                     "ground truth: a simulated data set folder or its gt/ folder (default: "
                     "OUTDIR/gt, which run copies)")->type_name("DIR");
      sub.add_flag("--json", a->json, "print JSON instead of the table");
      return [a]() { return run_eval(*a); };
    }};

STEREOMAP_REGISTER_COMMAND(kSpec);

}  // namespace
}  // namespace stereomap::cli
