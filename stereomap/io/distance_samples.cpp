#include "stereomap/io/distance_samples.h"

#include "stereomap/io/csv.h"

namespace stereomap::io {

Expected<std::vector<mapping::DistanceSample>> read_distance_samples(
    const std::filesystem::path& path, double mm_per_unit) {
  constexpr const char* kColumns = "disparity_px, distance";
  auto csv = CsvFile::read(path, {CsvHeader::kOptional, CsvSeparator::kCommasSemicolonsBlanks});
  if (!csv) return csv.status();
  std::vector<mapping::DistanceSample> samples;
  for (const CsvRecord& r : csv->records()) {
    STEREOMAP_RETURN_IF_ERROR(csv->check_field_count(r, 2, kColumns));
    auto disparity = csv->number(r, 0, "disparity_px");
    if (!disparity) return disparity.status();
    auto distance = csv->number(r, 1, "distance");
    if (!distance) return distance.status();
    samples.push_back({*disparity, *distance * mm_per_unit});
  }
  if (samples.empty()) return Status::error(csv->name() + ": no samples");
  return samples;
}

}  // namespace stereomap::io
