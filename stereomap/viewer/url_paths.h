#pragma once
// How a request's URL becomes a file inside the run folder and nothing else. Kept apart from the
// server so that each refusal rule is unit-tested on its own (url_paths_test.cpp); the server
// answers every refusal with 404.

#include <filesystem>
#include <string>
#include <string_view>

#include "stereomap/core/status.h"

namespace stereomap::viewer {

/// Percent-decodes the path part of a request target (the caller strips `?query`). Fails on a
/// malformed escape (`%zz`, a lone `%`), on an encoded separator (`%2f`, `%5c`) and on NUL
/// (`%00`): none has a use in a run's file names, and each is a classic way around path checks.
Expected<std::string> decode_url_path(std::string_view raw);

/// The regular file that `relative` (decoded, '/'-separated, relative to `root`) names under
/// `root`, which must be canonical. Refused: an empty or absolute path; empty, `.` and `..`
/// segments; backslashes; a file whose canonical path (symlinks resolved) is not strictly inside
/// `root`; anything that is not a regular file (directories are never listed).
Expected<std::filesystem::path> resolve_file_under(const std::filesystem::path& root,
                                                   std::string_view relative);

/// The Content-Type the viewer sends for a file, by its extension (lower-case match);
/// `application/octet-stream` for anything unknown.
std::string_view content_type_for(std::string_view file_name);

/// True for an IPv4 address in 127.0.0.0/8, IPv6 `::1` (also IPv4-mapped `::ffff:127.x.x.x`) and
/// the name `localhost`.
bool is_loopback_address(std::string_view address);

/// True when an HTTP Host header ("127.0.0.1:8080", "localhost", "[::1]:80") names the loopback.
/// A server bound to the loopback refuses other Host values, so that a web page elsewhere cannot
/// read a run through DNS rebinding.
bool is_loopback_host_header(std::string_view host);

}  // namespace stereomap::viewer
