#include "stereomap/core/progress.h"

#include <unistd.h>

#include <cstdio>

#include "stereomap/core/stderr_lock.h"

namespace stereomap {

Progress::Progress(std::string label, long total, std::FILE* stream)
    : Progress(std::move(label), total, stream, isatty(fileno(stream)) != 0) {}

Progress::Progress(std::string label, long total, std::FILE* stream, bool enabled)
    : label_(std::move(label)), total_(total), stream_(stream), enabled_(enabled),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

std::string Progress::format(const std::string& label, long done, long total, double elapsed_s,
                             const std::string& note) {
  // A rate over less than kMinRateSeconds says nothing (the first frame 0.16 µs after the start
  // showed 6 250 000 fps): "-- fps" and no ETA until then.
  const bool measured = elapsed_s >= kMinRateSeconds && done > 0;
  const double rate = measured ? static_cast<double>(done) / elapsed_s : 0.0;
  char rate_text[32] = "-- fps";
  if (measured) std::snprintf(rate_text, sizeof rate_text, "%.1f fps", rate);
  char buf[256];
  if (total > 0) {
    char eta_text[32] = "ETA --";
    if (measured) {
      std::snprintf(eta_text, sizeof eta_text, "ETA %.0fs",
                    static_cast<double>(total - done) / rate);
    }
    std::snprintf(buf, sizeof buf, "%s %ld/%ld (%3.0f%%) %s %s", label.c_str(), done, total,
                  100.0 * static_cast<double>(done) / static_cast<double>(total), rate_text,
                  eta_text);
  } else {
    std::snprintf(buf, sizeof buf, "%s %ld %s", label.c_str(), done, rate_text);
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
  const std::lock_guard lock(stderr_mutex());
  std::fprintf(stream_, "\r\033[K%s", format(label_, done, total_, elapsed, note).c_str());
  std::fflush(stream_);
  drawn_ = true;
}

void Progress::finish() {
  if (enabled_ && drawn_) {
    const std::lock_guard lock(stderr_mutex());
    std::fprintf(stream_, "\r\033[K");
    std::fflush(stream_);
  }
  drawn_ = false;
}

}  // namespace stereomap
