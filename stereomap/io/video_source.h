#pragma once
// Frame sources that are not folders of images: one stereo pair, and side-by-side stereo video
// (a file or a camera device) through OpenCV's VideoCapture.

#include <filesystem>
#include <string>
#include <vector>

#include "stereomap/io/frame_source.h"

namespace stereomap::io {

/// One pair, once; the camera is static at the origin (identity pose).
Expected<std::unique_ptr<FrameSource>> make_pair_source(const std::filesystem::path& left,
                                                        const std::filesystem::path& right);

/// Side-by-side video: each frame holds the left image in its left half and the right image
/// in its right half (an odd width is an error). `input` is a file path or "camera:N" for
/// device N. `poses` (optional, one per frame, e.g. from a poses CSV) gives odometry; without
/// it the camera is static at the origin. `max_frames` < 0 means no limit.
Expected<std::unique_ptr<FrameSource>> make_video_source(const std::string& input,
                                                         std::vector<Pose2D> poses,
                                                         long max_frames = -1);

}  // namespace stereomap::io
