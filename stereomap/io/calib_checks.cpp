#include "stereomap/io/calib_checks.h"

#include <string>

namespace stereomap::io::detail {

Expected<YAML::Node> parse_yaml(const std::filesystem::path& path, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::error(path.string() + ": not valid YAML (line " +
                         std::to_string(e.mark.line + 1) + ")");
  }
}

}  // namespace stereomap::io::detail
