#pragma once
// The web page's files (HTML, CSS, JavaScript modules), compiled into the binary at build time by
// cmake/EmbedFiles.cmake from stereomap/viewer/assets/, so `stereomap view` works from any folder.

#include <span>
#include <string_view>

namespace stereomap::viewer {

/// One embedded file: its URL path ("/index.html") and its bytes.
struct EmbeddedFile {
  std::string_view path;
  std::string_view bytes;
};

/// Every asset of the page, in the order listed in stereomap/viewer/CMakeLists.txt.
std::span<const EmbeddedFile> embedded_files();

}  // namespace stereomap::viewer
