#include "stereomap/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace stereomap {

Progress::Progress(std::string label, long total, std::FILE* stream)
    : Progress(std::move(label), total, stream, isatty(fileno(stream)) != 0) {}

Progress::Progress(std::string label, long total, std::FILE* stream, bool enabled)
    : label_(std::move(label)), total_(total), stream_(stream), enabled_(enabled),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

std::string Progress::format(const std::string& label, long done, long total, double elapsed_s,
                             const std::string& note) {
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  char buf[256];
  if (total > 0) {
    const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
    std::snprintf(buf, sizeof buf, "%s %ld/%ld (%3.0f%%) %.1f fps ETA %.0fs", label.c_str(), done,
                  total, 100.0 * static_cast<double>(done) / static_cast<double>(total), rate,
                  eta);
  } else {
    std::snprintf(buf, sizeof buf, "%s %ld %.1f fps", label.c_str(), done, rate);
  }
  std::string line = buf;
  if (!note.empty()) line += "  " + note;
  return line;
}

void Progress::update(long done, const std::string& note) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  // Redraw at most 10 times a second, and always for the last item.
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100) && done != total_) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  std::fprintf(stream_, "\r\033[K%s", format(label_, done, total_, elapsed, note).c_str());
  std::fflush(stream_);
  drawn_ = true;
}

void Progress::finish() {
  if (enabled_ && drawn_) {
    std::fprintf(stream_, "\r\033[K");
    std::fflush(stream_);
  }
  drawn_ = false;
}

}  // namespace stereomap
