#include "stereomap/viewer/url_paths.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstring>
#include <system_error>

namespace stereomap::viewer {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// True when `inner` is `outer` followed by at least one more component. Both are canonical, so a
// component-wise comparison is exact (a string prefix would accept "/runs/a2" under "/runs/a").
bool strictly_inside(const std::filesystem::path& outer, const std::filesystem::path& inner) {
  auto o = outer.begin();
  auto i = inner.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (i == inner.end() || *o != *i) return false;
  }
  return i != inner.end();
}

}  // namespace

Expected<std::string> decode_url_path(std::string_view raw) {
  std::string out;
  out.reserve(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const char c = raw[k];
    if (c != '%') {
      if (c == '\0') return Status::error("NUL byte in the path");
      out.push_back(c);
      continue;
    }
    if (k + 2 >= raw.size()) {
      return Status::error("truncated percent escape in the path");
    }
    const int hi = hex_value(raw[k + 1]);
    const int lo = hex_value(raw[k + 2]);
    if (hi < 0 || lo < 0) return Status::error("malformed percent escape in the path");
    const char decoded = static_cast<char>(hi * 16 + lo);
    if (decoded == '/' || decoded == '\\') {
      return Status::error("encoded path separator in the path");
    }
    if (decoded == '\0') return Status::error("encoded NUL in the path");
    out.push_back(decoded);
    k += 2;
  }
  return out;
}

Expected<std::filesystem::path> resolve_file_under(const std::filesystem::path& root,
                                                   std::string_view relative) {
  if (relative.empty()) return Status::error("empty path");
  if (relative.front() == '/') return Status::error("absolute path");
  if (relative.find('\\') != std::string_view::npos) return Status::error("backslash in path");
  std::filesystem::path candidate = root;
  std::size_t start = 0;
  while (start <= relative.size()) {
    std::size_t end = relative.find('/', start);
    if (end == std::string_view::npos) end = relative.size();
    const std::string_view segment = relative.substr(start, end - start);
    if (segment.empty()) return Status::error("empty path segment");
    if (segment == "." || segment == "..") return Status::error("dot segment in path");
    candidate /= std::string(segment);
    start = end + 1;
  }
  std::error_code ec;
  const std::filesystem::path resolved = std::filesystem::canonical(candidate, ec);
  if (ec) return Status::error("no such file");
  if (!strictly_inside(root, resolved)) return Status::error("resolves outside the run folder");
  const auto status = std::filesystem::status(resolved, ec);
  if (ec || status.type() != std::filesystem::file_type::regular) {
    return Status::error("not a regular file");
  }
  return resolved;
}

std::string_view content_type_for(std::string_view file_name) {
  struct Entry {
    std::string_view extension;
    std::string_view type;
  };
  // The run folder's own formats come first: .cd/.sd are ASCII text (contracts.md), PGM is the
  // ROS map_server raster, YAML its metadata.
  static constexpr std::array<Entry, 14> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".json", "application/json"},
      {".cd", "text/plain; charset=us-ascii"},
      {".sd", "text/plain; charset=us-ascii"},
      {".csv", "text/csv; charset=utf-8"},
      {".txt", "text/plain; charset=utf-8"},
      {".yaml", "application/yaml"},
      {".pgm", "image/x-portable-graymap"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".svg", "image/svg+xml"},
  }};
  const std::string name = lower(file_name);
  for (const auto& entry : kTypes) {
    if (ends_with(name, entry.extension)) return entry.type;
  }
  return "application/octet-stream";
}

bool is_loopback_address(std::string_view address) {
  if (lower(address) == "localhost") return true;
  const std::string text(address);
  in_addr v4{};
  if (inet_pton(AF_INET, text.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  in6_addr v6{};
  if (inet_pton(AF_INET6, text.c_str(), &v6) == 1) {
    if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
    return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
  }
  return false;
}

bool is_loopback_host_header(std::string_view host) {
  std::string_view name = host;
  if (!name.empty() && name.front() == '[') {
    const std::size_t close = name.find(']');
    if (close == std::string_view::npos) return false;
    const std::string_view rest = name.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return false;
    name = name.substr(1, close - 1);
  } else if (const std::size_t colon = name.rfind(':'); colon != std::string_view::npos) {
    // Without brackets only one colon can be there (host:port); a bare IPv6 is not a valid Host.
    if (name.find(':') != colon) return false;
    name = name.substr(0, colon);
  }
  return !name.empty() && is_loopback_address(name);
}

}  // namespace stereomap::viewer
