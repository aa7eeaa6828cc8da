#pragma once
// A stereomap data set (dataset.h) as a FrameSource: what `stereomap run DIR` reads when DIR holds
// calib.yaml and poses.csv. The images are read frame by frame, as the run asks for them.

#include <memory>

#include "stereomap/io/dataset.h"
#include "stereomap/io/frame_source.h"

namespace stereomap::io {

/// Whether the frames carry gt/disparity: read only for `--matcher ground-truth`, whose
/// disparity it is; every other matcher leaves StereoFrame::gt_disparity empty.
enum class GtDisparity { kSkip, kRead };

/// The data set's frames in poses.csv order: both images, the odometry, the true pose when
/// poses.csv has it, the ranges of the frame's sonar.csv line (no echo as 0, the grids'
/// convention; none for a frame sonar.csv lacks) and, with kRead, gt/disparity. Frames are named
/// "left/NNNNNN.png"; a frame whose files cannot be read is an error naming the file, and the
/// next call goes on with the frame after it. rate_hz() comes from the first and last time
/// stamps (0 for fewer than two frames).
std::unique_ptr<FrameSource> make_dataset_source(Dataset dataset, GtDisparity gt_disparity);

}  // namespace stereomap::io
