#include "stereomap/core/files.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace stereomap {

namespace fs = std::filesystem;

Status write_file_atomically(const fs::path& path,
                             const std::function<Status(std::ostream&)>& write) {
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Status::error(path.string() + ": cannot open for writing: " + std::strerror(errno));
    }
    Status st = write(out);
    out.flush();
    if (!st || !out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      if (!st) return st;
      return Status::error(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Status::error(path.string() + ": cannot rename temporary file: " + ec.message());
  }
  return Status::ok();
}

Status write_file_atomically(const fs::path& path, std::string_view bytes) {
  return write_file_atomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return Status::ok();
  });
}

Expected<std::string> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::error(path.string() + ": read failed");
  return ss.str();
}

}  // namespace stereomap
