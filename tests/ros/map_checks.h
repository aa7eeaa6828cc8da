#pragma once
// Checks that bag_run_test and live_node_test share: what stereomap writes on ROS topics (the
// /map grid, the /path) against the run folder's map and the data set's odometry.

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>

#include "stereomap/io/dataset.h"
#include "stereomap/io/ros_map.h"
#include "stereomap/ros/bag_file.h"

namespace stereomap {

/// The OccupancyGrid cell that map.pgm's value `pgm` stands for.
inline std::int8_t grid_value(std::uint8_t pgm) {
  return pgm == io::kPgmOccupied ? 100 : pgm == io::kPgmFree ? 0 : -1;
}

/// `grid` is `map` cell for cell, at its origin and resolution, and has occupied cells. A fatal
/// failure when the sizes differ: call it inside ASSERT_NO_FATAL_FAILURE.
inline void expect_grid_is_map(const ros::OccupancyGridMsg& grid, const io::RosMap& map) {
  ASSERT_EQ(grid.width, map.cells.width());
  ASSERT_EQ(grid.height, map.cells.height());
  EXPECT_NEAR(grid.origin_x_m, map.origin_x_m, 1e-9);
  EXPECT_NEAR(grid.origin_y_m, map.origin_y_m, 1e-9);
  EXPECT_NEAR(grid.resolution_m, map.resolution_m, 1e-6);
  int mismatched = 0, occupied = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const std::int8_t v = grid.data[static_cast<std::size_t>(y * grid.width + x)];
      mismatched += v != grid_value(map.cells(x, y));
      occupied += v == 100;
    }
  }
  EXPECT_EQ(mismatched, 0);
  EXPECT_GT(occupied, 0);
}

/// `path` holds the first `frames` frames' odometry of `ds`, in metres. A fatal failure when
/// its length differs: call it inside ASSERT_NO_FATAL_FAILURE.
inline void expect_path_is_odometry(const ros::PathMsg& path, const io::Dataset& ds,
                                    std::size_t frames) {
  ASSERT_EQ(path.poses.size(), frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const Pose2D& odo = ds.frames()[i].odometry;
    EXPECT_NEAR(path.poses[i].x_m, odo.x_mm / 1000.0, 1e-9) << i;
    EXPECT_NEAR(path.poses[i].y_m, odo.y_mm / 1000.0, 1e-9) << i;
  }
}

}  // namespace stereomap
