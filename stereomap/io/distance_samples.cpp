#include "stereomap/io/distance_samples.h"

#include <charconv>
#include <string>

#include "stereomap/core/files.h"

namespace stereomap::io {

Expected<std::vector<mapping::DistanceSample>> read_distance_samples(
    const std::filesystem::path& path, double mm_per_unit) {
  auto text = read_file(path);
  if (!text) return text.status();
  const std::string name = path.string();
  std::vector<mapping::DistanceSample> samples;
  std::size_t start = 0;
  int number = 0;
  bool seen_data_or_header = false;
  while (start < text->size()) {
    std::size_t nl = text->find('\n', start);
    if (nl == std::string::npos) nl = text->size();
    std::string line = text->substr(start, nl - start);
    start = nl + 1;
    ++number;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    std::vector<double> values;
    bool numeric = true;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && line[i] == ' ') ++i;
      if (i == line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ') ++j;
      double v = 0;
      const auto r = std::from_chars(line.data() + i, line.data() + j, v);
      if (r.ec != std::errc() || r.ptr != line.data() + j) numeric = false;
      values.push_back(v);
      i = j;
    }
    if (values.empty()) continue;
    if (!numeric && !seen_data_or_header) {
      seen_data_or_header = true;  // the header line
      continue;
    }
    seen_data_or_header = true;
    if (!numeric || values.size() != 2) {
      return Status::error(name + ":" + std::to_string(number) +
                           ": expected 'disparity_px, distance' (two numbers)");
    }
    samples.push_back({values[0], values[1] * mm_per_unit});
  }
  if (samples.empty()) return Status::error(name + ": no samples");
  return samples;
}

}  // namespace stereomap::io
