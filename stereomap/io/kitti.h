#pragma once
// The KITTI odometry layout: `image_0/` + `image_1/` (or `image_l/` + `image_r/`) with
// 000000.png…, `calib.txt` with the 3×4 projection matrices P0 and P1 (metres), optional
// `poses.txt` (one 3×4 camera-to-world matrix per line, camera frame x right, y down, z forward)
// and optional `times.txt` (seconds).

#include <filesystem>
#include <vector>

#include "stereomap/io/frame_source.h"

namespace stereomap::io {

struct KittiSequence {
  std::vector<std::filesystem::path> left;   ///< sorted image paths
  std::vector<std::filesystem::path> right;
  StereoRig rig;                          ///< from P0/P1 (fx, cx, cy; baseline in mm)
  std::vector<Pose2D> camera_poses;       ///< planar camera poses (empty without poses.txt)
  std::vector<double> times_s;            ///< empty without times.txt
};

/// Reduces a KITTI camera pose (row-major 3×4 [R|t], metres, in the first camera's frame) to a
/// planar pose on the ground plane: world x = camera z (forward), world y = -camera x (left),
/// heading from the camera's forward axis. The camera is assumed to stay roughly level.
Pose2D kitti_pose_to_planar(const double m[12]);

/// Reads the layout's file lists, calibration, poses and times; errors name the file and line.
Expected<KittiSequence> read_kitti(const std::filesystem::path& dir);

/// True when `dir` looks like a KITTI sequence (has calib.txt and an image pair folder).
bool is_kitti_dir(const std::filesystem::path& dir);

/// A FrameSource over a KITTI sequence. Robot poses are the planar camera poses moved back by
/// the mount (robot = camera ∘ mount⁻¹), so the mount in the config places the camera again.
std::unique_ptr<FrameSource> make_kitti_source(KittiSequence seq, const Mount& mount);

}  // namespace stereomap::io
