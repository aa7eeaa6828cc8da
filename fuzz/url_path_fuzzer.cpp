// The viewer's request path to file mapping (decode_url_path then resolve_file_under, as the
// server calls them), over a run folder with a file, a subfolder and symlinks that point out of
// it. Property: whatever resolves is a regular file strictly inside the root.
#include <unistd.h>

#include "fuzz/fuzz_common.h"
#include "stereomap/viewer/url_paths.h"

namespace fs = std::filesystem;

namespace {
fs::path make_root() {
  using namespace stereomap;
  fuzz::write_scratch("outside.txt", "secret");
  fuzz::write_scratch("run/map.yaml", "image: map.pgm\n");
  fuzz::write_scratch("run/debug/000000.png", "png");
  const fs::path root = fs::canonical(fuzz::scratch_dir() / "run");
  std::error_code ec;
  fs::create_symlink("../outside.txt", root / "escape.txt", ec);
  fs::create_symlink("/etc", root / "etc", ec);
  fs::create_symlink("map.yaml", root / "alias.yaml", ec);
  return root;
}

bool strictly_inside(const fs::path& root, const fs::path& p) {
  const std::string r = root.string() + "/";
  return p.string().compare(0, r.size(), r) == 0 && p.string().size() > r.size();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace stereomap;
  static const fs::path root = make_root();
  const std::string_view raw = fuzz::as_text(data, size);
  (void)viewer::is_loopback_host_header(raw);
  (void)viewer::content_type_for(raw);
  auto decoded = viewer::decode_url_path(raw);
  fuzz::check_one_line(decoded.status());
  if (!decoded) return 0;
  auto file = viewer::resolve_file_under(root, *decoded);
  if (!file) return 0;
  std::error_code ec;
  const fs::path real = fs::canonical(*file, ec);
  if (ec || !strictly_inside(root, real) || !fs::is_regular_file(real, ec)) {
    fuzz::broken("resolve_file_under returned a path outside the run folder");
  }
  return 0;
}
