#include "stereomap/core/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace stereomap {

namespace fs = std::filesystem;

Status write_file_atomically(const fs::path& path,
                             const std::function<Status(std::ostream&)>& write,
                             Durability durability) {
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
  // On disk before the rename, so that after a power cut the name holds either the old file or
  // the whole new one (a delayed-allocation file system may otherwise keep the name and lose
  // the data); then the folder, so that the rename itself is on disk.
  if (durability == Durability::kPowerCut) {
    if (Status st = sync_path(tmp, path); !st) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return st;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    // The rename's reason, not the removal's (which succeeds and would say "Success").
    const std::string reason = ec.message();
    fs::remove(tmp, ec);
    return Status::error(path.string() + ": cannot rename temporary file: " + reason);
  }
  if (durability == Durability::kCrash) return Status::ok();
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  return sync_path(folder, folder);
}

Status sync_path(const fs::path& path, const fs::path& name) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::error(name.string() + ": cannot open to sync: " + std::strerror(errno));
  const bool ok = ::fsync(fd) == 0;
  const int error = errno;
  ::close(fd);
  if (!ok) {
    return Status::error(name.string() + ": sync to disk failed: " + std::strerror(error) +
                         (error == ENOSPC ? " (disk full)" : ""));
  }
  return Status::ok();
}

Status write_file_atomically(const fs::path& path, std::string_view bytes, Durability durability) {
  return write_file_atomically(
      path,
      [&](std::ostream& out) {
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        return Status::ok();
      },
      durability);
}

Status check_regular_file(const fs::path& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return Status::error(path.string() + ": no such file");
  const char* kind = nullptr;
  switch (st.type()) {
    case fs::file_type::regular: return Status::ok();
    case fs::file_type::directory: kind = "a directory"; break;
    case fs::file_type::fifo: kind = "a FIFO"; break;
    case fs::file_type::character: kind = "a character device"; break;
    case fs::file_type::block: kind = "a block device"; break;
    case fs::file_type::socket: kind = "a socket"; break;
    default: kind = "not a file"; break;
  }
  return Status::error(path.string() + ": not a regular file (" + kind + ")");
}

Expected<std::string> read_file(const fs::path& path) {
  // A missing file keeps the open() error below; anything else that is not a regular file is
  // refused before it is opened.
  std::error_code ec;
  if (fs::exists(path, ec)) STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::error(path.string() + ": read failed");
  return ss.str();
}

Expected<std::string> read_file(const fs::path& path, std::uintmax_t max_bytes,
                                std::string_view what) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    STEREOMAP_RETURN_IF_ERROR(check_regular_file(path));
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec && size > max_bytes) {
      return Status::error(path.string() + ": " + std::to_string(size) + " bytes, more than the " +
                           std::to_string(max_bytes) + " bytes " + std::string(what) + " may have");
    }
  }
  return read_file(path);
}

}  // namespace stereomap
