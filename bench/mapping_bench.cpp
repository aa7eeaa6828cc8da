// Mapping stages per frame on a typical frame: 10 planes from the thesis's 320×240 head (the
// thesis's fig. 3.9 shows about 10 boxes after spike smoothing), the robot driving down a
// corridor at 0.5 m/s and 10 Hz. Peers in the same binary: OpenCV's LineIterator for the line
// traversal, a dense fixed-size array for the occupancy update, std::unordered_set for the
// per-frame de-duplication. Figures: docs/performance.md, "Mapping".

#include <benchmark/benchmark.h>

#include <random>
#include <unordered_set>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "stereomap/core/thesis_rig.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/mapping/distance.h"
#include "stereomap/mapping/frame_cells.h"
#include "stereomap/mapping/occupancy.h"
#include "stereomap/mapping/projection.h"
#include "stereomap/mapping/rasterize.h"
#include "stereomap/mapping/sonar.h"

namespace stereomap::mapping {
namespace {

// Ten planes at levels 5..20 (4.5 m down to 1.1 m with f·B = 22500), 10..80 columns wide.
std::vector<Plane> typical_planes(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> level(5, 20), width(10, 80), left(0, 239);
  std::vector<Plane> planes;
  for (int i = 0; i < 10; ++i) {
    Plane p;
    p.level = level(rng);
    p.disparity_px = p.level;
    p.min_x = left(rng);
    p.max_x = std::min(319, p.min_x + width(rng));
    p.min_y = 60;
    p.max_y = 180;
    planes.push_back(p);
  }
  return planes;
}

Pose2D corridor_pose(std::int64_t frame) {
  return {50.0 * static_cast<double>(frame % 100000), 0.0, 0.0};
}

struct Pipeline {
  Pipeline()
      : distance(*DistanceModel::create(pinhole_distance(kThesisRig))),
        projector(*Projector::create({}, kThesisRig, Mount{deg_to_rad(270), 215.9, 0, 470, 0})),
        raster(*FrameRasterizer::create(GridGeometry{100})),
        occupancy(*OccupancyGrid::create(GridGeometry{100})),
        detections(*DetectionGrid::create(GridGeometry{100})),
        planes(typical_planes(1)) {}
  DistanceModel distance;
  Projector projector;
  FrameRasterizer raster;
  OccupancyGrid occupancy;
  DetectionGrid detections;
  std::vector<Plane> planes;
  ProjectedFrame projected;
  FrameCells cells;

  // The one frame that the rasterisation benchmarks take apart: the planes seen at (5 m, 5 m).
  void project_fixed_frame() {
    (void)projector.project(planes, distance, Pose2D{5000, 5000, 0}, projected);
  }
};

// The whole mapping work of one frame, as `run` will do it: project, rasterise, update both
// grids, format the .cd record.
void BM_MappingFrame(benchmark::State& state) {
  Pipeline p;
  std::int64_t frame = 0;
  double bytes = 0, hits = 0, misses = 0;
  for (auto _ : state) {
    const Pose2D robot = corridor_pose(frame++);
    (void)p.projector.project(p.planes, p.distance, robot, p.projected);
    p.raster.rasterize(p.projected, p.cells);
    p.occupancy.update(p.cells);
    p.detections.update(p.cells);
    const std::string text = io::format_cd_frame(
        io::make_cd_frame(robot, p.projected.segments, p.cells, &p.occupancy, GridGeometry{100}));
    benchmark::DoNotOptimize(text.data());
    bytes += static_cast<double>(text.size());
    hits += static_cast<double>(p.cells.hits.size());
    misses += static_cast<double>(p.cells.misses.size());
  }
  state.SetItemsProcessed(state.iterations());
  const double n = static_cast<double>(state.iterations());
  state.counters["cd_bytes_per_frame"] = bytes / n;
  state.counters["hits_per_frame"] = hits / n;
  state.counters["misses_per_frame"] = misses / n;
}
BENCHMARK(BM_MappingFrame);

// Projection of the 10 planes alone.
void BM_Project(benchmark::State& state) {
  Pipeline p;
  std::int64_t frame = 0;
  for (auto _ : state) {
    (void)p.projector.project(p.planes, p.distance, corridor_pose(frame++), p.projected);
    benchmark::DoNotOptimize(p.projected.segments.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Project);

// Rasterise + occupancy update of one projected frame (the figure).
void BM_RasterizeAndUpdate(benchmark::State& state) {
  Pipeline p;
  p.project_fixed_frame();
  for (auto _ : state) {
    p.raster.rasterize(p.projected, p.cells);
    p.occupancy.update(p.cells);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RasterizeAndUpdate);

// Occupancy update of one fixed frame: our sparse tiled grid against a dense fixed array.
FrameCells fixed_frame() {
  Pipeline p;
  p.project_fixed_frame();
  p.raster.rasterize(p.projected, p.cells);
  return p.cells;
}

void BM_OccupancyUpdate_Sparse(benchmark::State& state) {
  const FrameCells cells = fixed_frame();
  auto grid = *OccupancyGrid::create(GridGeometry{100});
  for (auto _ : state) grid.update(cells);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OccupancyUpdate_Sparse);

void BM_OccupancyUpdate_DenseReference(benchmark::State& state) {
  // The bounded alternative: a 200 × 200 array (20 m × 20 m) that cannot grow.
  const FrameCells cells = fixed_frame();
  std::vector<float> dense(200 * 200, 0.0f);
  const float hit = static_cast<float>(logit(0.7)), miss = static_cast<float>(logit(0.4));
  const float lo = static_cast<float>(logit(0.12)), hi = static_cast<float>(logit(0.97));
  auto at = [&](CellIndex c) -> float& {
    return dense[static_cast<std::size_t>(c.y * 200 + c.x)];
  };
  for (const auto* list : {&cells.hits, &cells.misses}) {
    for (CellIndex c : *list) {
      if (c.x < 0 || c.y < 0 || c.x >= 200 || c.y >= 200) {
        state.SkipWithError("frame does not fit the dense reference");
        return;
      }
    }
  }
  for (auto _ : state) {
    for (CellIndex c : cells.hits) at(c) = std::clamp(at(c) + hit, lo, hi);
    for (CellIndex c : cells.misses) at(c) = std::clamp(at(c) + miss, lo, hi);
    benchmark::DoNotOptimize(dense.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OccupancyUpdate_DenseReference);

// Frame rasterisation with our O(1)-clear CellSet against std::unordered_set.
void BM_Rasterize_CellSet(benchmark::State& state) {
  Pipeline p;
  p.project_fixed_frame();
  for (auto _ : state) {
    p.raster.rasterize(p.projected, p.cells);
    benchmark::DoNotOptimize(p.cells.misses.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Rasterize_CellSet);

void BM_Rasterize_UnorderedSet(benchmark::State& state) {
  Pipeline p;
  p.project_fixed_frame();
  const GridGeometry g{100};
  std::unordered_set<std::uint64_t> seen;
  std::vector<CellIndex> hits, misses;
  auto key = [](CellIndex c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x)) << 32) |
           static_cast<std::uint32_t>(c.y);
  };
  for (auto _ : state) {
    seen.clear();
    hits.clear();
    misses.clear();
    const CellIndex cam = g.cell_of({p.projected.camera.x_mm, p.projected.camera.y_mm});
    for (const WorldSegment& s : p.projected.segments) {
      trace_line(g.cell_of(s.a_mm), g.cell_of(s.b_mm), LineEnd::kInclude, [&](CellIndex c) {
        if (seen.insert(key(c)).second) hits.push_back(c);
      });
    }
    auto miss = [&](CellIndex c) {
      if (seen.insert(key(c)).second) misses.push_back(c);
    };
    for (std::size_t i = 0, n = hits.size(); i < n; ++i) {
      trace_line(cam, hits[i], LineEnd::kExclude, miss);
    }
    for (Point2 e : p.projected.free_ends) trace_line(cam, g.cell_of(e), LineEnd::kExclude, miss);
    benchmark::DoNotOptimize(misses.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Rasterize_UnorderedSet);

// Line traversal alone: 1000 random lines of up to 60 cells, ours against cv::LineIterator.
std::vector<std::pair<CellIndex, CellIndex>> random_lines() {
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> u(0, 59);
  std::vector<std::pair<CellIndex, CellIndex>> lines;
  for (int i = 0; i < 1000; ++i) lines.push_back({{u(rng), u(rng)}, {u(rng), u(rng)}});
  return lines;
}

void BM_TraceLine_Ours(benchmark::State& state) {
  const auto lines = random_lines();
  for (auto _ : state) {
    int sum = 0;
    for (const auto& [a, b] : lines) {
      trace_line(a, b, LineEnd::kInclude, [&](CellIndex c) { sum += c.x ^ c.y; });
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(lines.size()));
}
BENCHMARK(BM_TraceLine_Ours);

void BM_TraceLine_OpenCvLineIterator(benchmark::State& state) {
  const auto lines = random_lines();
  for (auto _ : state) {
    int sum = 0;
    for (const auto& [a, b] : lines) {
      cv::LineIterator it(cv::Point(a.x, a.y), cv::Point(b.x, b.y), 8);
      for (int i = 0; i < it.count; ++i, ++it) sum += it.pos().x ^ it.pos().y;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(lines.size()));
}
BENCHMARK(BM_TraceLine_OpenCvLineIterator);

// The sonar baseline: 16 readings of 0.6–4 m per frame.
void BM_SonarFrame(benchmark::State& state) {
  auto grid = *SonarGrid::create(GridGeometry{100});
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> r(600, 4000);
  std::vector<double> ranges(16);
  std::int64_t frame = 0;
  for (auto _ : state) {
    for (double& v : ranges) v = r(rng);
    benchmark::DoNotOptimize(grid.update(corridor_pose(frame++), ranges));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SonarFrame);

}  // namespace
}  // namespace stereomap::mapping

BENCHMARK_MAIN();
