#include "stereomap/sim/simulate.h"

#include <cmath>

#include "stereomap/core/cv_interop.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/sim/renderer.h"
#include "stereomap/sim/sonar.h"
#include "stereomap/sim/trajectory.h"
#include "stereomap/sim/world.h"

namespace stereomap::sim {

Status validate(const SimulateOptions& o) {
  if (o.max_frames < 0) {
    return Status::error("frames = " + std::to_string(o.max_frames) + ": must be >= 0");
  }
  return Status::ok();
}

stereo::Calibration calibration_of(const CameraRig& camera) {
  stereo::Calibration c;
  const StereoRig rig = camera.rig();
  c.image_width = camera.width;
  c.image_height = camera.height;
  c.rectified = true;
  c.rectified_intrinsics = rig.intrinsics;
  c.baseline_mm = rig.baseline_mm;
  c.mount = camera.mount();
  return c;
}

Expected<SimulateStats> simulate_dataset(const Scene& scene, const SimulateOptions& options,
                                         const std::filesystem::path& out_dir,
                                         const SimulateProgress& progress) {
  STEREOMAP_RETURN_IF_ERROR(validate(options));
  STEREOMAP_RETURN_IF_ERROR(validate(scene));
  auto world = World::build(scene);
  if (!world) return world.status();
  auto renderer = Renderer::create(*world, scene.camera);
  if (!renderer) return renderer.status();
  const std::vector<TrajectorySample> traj =
      sample_trajectory(scene.path, scene.odometry, options.seed);
  const int total = options.max_frames > 0
                        ? std::min(options.max_frames, static_cast<int>(traj.size()))
                        : static_cast<int>(traj.size());

  std::optional<io::SonarSetup> sonar;
  if (scene.sonar.enabled) {
    io::SonarSetup s;
    for (const Transducer& t : scene.sonar.transducers) s.transducers.push_back({t.x_mm, t.y_mm, t.yaw_deg});
    s.cone_deg = scene.sonar.cone_deg;
    s.min_range_mm = scene.sonar.min_range_mm;
    s.max_range_mm = scene.sonar.max_range_mm;
    sonar = s;
  }
  auto writer = io::DatasetWriter::create(out_dir, calibration_of(scene.camera), sonar,
                                          options.overwrite);
  if (!writer) return writer.status();
  STEREOMAP_RETURN_IF_ERROR(writer->write_extra("scene.json", scene_to_json(scene)));

  GroundTruth gt = GroundTruth::create(**world, scene);
  SimulateStats stats;
  StereoRender frame;
  for (int i = 0; i < total; ++i) {
    const TrajectorySample& ts = traj[static_cast<std::size_t>(i)];
    renderer->render(ts.truth, options.seed, i, frame);
    gt.add_view(frame);
    std::vector<double> ranges;
    if (sonar) ranges = sonar_readings(**world, scene.sonar, ts.truth, options.seed, i);
    io::DatasetFrame rec{ts.frame, ts.time_s, ts.odometry, ts.truth};
    STEREOMAP_RETURN_IF_ERROR(writer->write_frame(rec, as_mat(frame.left), as_mat(frame.right),
                                                  as_mat(frame.disparity),
                                                  as_mat(frame.depth_mm),
                                                  sonar ? &ranges : nullptr));
    if (i > 0) {
      const Pose2D& a = traj[static_cast<std::size_t>(i - 1)].truth;
      stats.path_length_mm += std::hypot(ts.truth.x_mm - a.x_mm, ts.truth.y_mm - a.y_mm);
    }
    stats.mean_exposure_ms += frame.exposure_ms;
    stats.mean_gain += frame.gain;
    ++stats.frames;
    // The maps are rewritten now and then so an interrupted run still has them.
    if ((i + 1) % 100 == 0 || i + 1 == total) {
      STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out_dir / "gt" / "map", gt.full_map()));
      STEREOMAP_RETURN_IF_ERROR(io::write_ros_map(out_dir / "gt" / "visible", gt.visible_map()));
    }
    if (progress) progress(i + 1, total);
  }
  // Doorways, for map evaluation (is a doorway left open?).
  std::string doors = "# stereomap doorways 1: one line per doorway, its opening on the floor plan\nwall,x0_mm,y0_mm,x1_mm,y1_mm\n";
  for (std::size_t wi = 0; wi < scene.walls.size(); ++wi) {
    const Wall& w = scene.walls[wi];
    for (const Doorway& d : w.doorways) {
      Point2 ends[2];
      const double at[2] = {d.from_mm, d.to_mm};
      for (int e = 0; e < 2; ++e) {
        double along = 0;
        ends[e] = w.points.back();
        for (std::size_t k = 1; k < w.points.size(); ++k) {
          const Point2 a = w.points[k - 1], b = w.points[k];
          const double len = std::hypot(b.x - a.x, b.y - a.y);
          if (at[e] <= along + len) {
            ends[e] = a + ((at[e] - along) / len) * (b - a);
            break;
          }
          along += len;
        }
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, "%zu,%.1f,%.1f,%.1f,%.1f\n", wi, ends[0].x, ends[0].y,
                    ends[1].x, ends[1].y);
      doors += buf;
    }
  }
  STEREOMAP_RETURN_IF_ERROR(writer->write_extra("gt/doorways.csv", doors));
  stats.visibility = gt.stats();
  if (stats.frames > 0) {
    stats.mean_exposure_ms /= stats.frames;
    stats.mean_gain /= stats.frames;
  }
  return stats;
}

}  // namespace stereomap::sim
