#pragma once
// Crash-safe file output: whole files go to a temporary sibling and are renamed into place, so
// a reader never sees half a file and a kill leaves the previous version intact.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

#include "stereomap/core/status.h"

namespace stereomap {

/// What a whole-file write survives.
enum class Durability {
  /// The file is fsync()ed before the rename and its folder after: after a power cut `path` is
  /// the old file or the whole new one.
  kPowerCut,
  /// Rename only: a reader or a killed process never sees half a file, but a power cut may leave
  /// `path` empty. For files cheap to lose and written often (a run's thumbnails: two fsync()s
  /// cost 3–6 ms per file on the disk of docs/formats.md, "Thumbnails").
  kCrash,
};

/// Writes `path` by calling `write` on a stream to `path.tmp-<pid>` and renaming it over `path`
/// (with kPowerCut, the default, fsync()ing the file first and the folder after). On any failure
/// the temporary file is removed and `path` is left untouched.
Status write_file_atomically(const std::filesystem::path& path,
                             const std::function<Status(std::ostream&)>& write,
                             Durability durability = Durability::kPowerCut);

/// fsync()s the file or folder `path`; errors name `name` (the file the user knows).
Status sync_path(const std::filesystem::path& path, const std::filesystem::path& name);

/// Convenience: atomically writes `bytes` to `path`.
Status write_file_atomically(const std::filesystem::path& path, std::string_view bytes,
                             Durability durability = Durability::kPowerCut);

/// OK when `path` names a regular file (symlinks followed). Otherwise "PATH: no such file" or
/// "PATH: not a regular file (a FIFO)" (a directory, a device, a socket): readers check this
/// before they open an input, because opening a FIFO or a device can block for ever.
Status check_regular_file(const std::filesystem::path& path);

/// Reads a whole regular file (one that exists must pass check_regular_file); the error names
/// the file.
Expected<std::string> read_file(const std::filesystem::path& path);

/// The size limit of the small hand-written files: configurations, scenes, calibrations
/// (docs/formats.md#limits). Each is a few KiB; one this large is a wrong file, and reading it
/// whole into a parser would cost memory for nothing.
inline constexpr std::uintmax_t kMaxSettingsFileBytes = 16u << 20;

/// read_file(), refusing (before reading) a file of more than `max_bytes`:
/// "PATH: N bytes, more than the LIMIT bytes WHAT may have".
Expected<std::string> read_file(const std::filesystem::path& path, std::uintmax_t max_bytes,
                                std::string_view what);

}  // namespace stereomap
