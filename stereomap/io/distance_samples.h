#pragma once
// The samples file of `stereomap fit-distance` (docs/formats.md): measured (disparity, distance)
// pairs, as the thesis built its Table 3.3 by moving an object away step by step.

#include <filesystem>
#include <vector>

#include "stereomap/core/status.h"
#include "stereomap/mapping/distance.h"

namespace stereomap::io {

/// Reads two numbers per line (disparity in px, distance in the file's unit) by the CSV rules
/// (docs/formats.md#csv-files) with any run of commas, semicolons and blanks as the separator;
/// a first line whose first field is not a number is the column header. Distances are
/// multiplied by `mm_per_unit` (1 for mm). Errors name the file and line; a file without
/// samples is an error.
Expected<std::vector<mapping::DistanceSample>> read_distance_samples(
    const std::filesystem::path& path, double mm_per_unit);

}  // namespace stereomap::io
