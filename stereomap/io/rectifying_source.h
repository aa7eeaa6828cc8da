#pragma once
// A raw (unrectified) camera's frames, rectified on the way: the FrameSource `stereomap run`
// wraps around any input whose calibration says `rectified: false`.

#include <memory>

#include "stereomap/io/frame_source.h"
#include "stereomap/stereo/rectify.h"

namespace stereomap::io {

/// Each frame of `inner` with its pair rectified by `rectifier` (maps made once, by
/// stereo::Rectifier::create); every other field as `inner` gave it. The end of `inner` and its
/// errors pass through; a pair rectify() refuses (not the calibration's size) is an error with
/// the frame's name in front. size() and rate_hz() are inner's.
std::unique_ptr<FrameSource> make_rectifying_source(std::unique_ptr<FrameSource> inner,
                                                    stereo::Rectifier rectifier);

}  // namespace stereomap::io
