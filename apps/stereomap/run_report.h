#pragma once
// The summary `run` and `demo` print after mapping.

#include <cstdio>
#include <string>

#include "stereomap/pipeline/runner.h"

namespace stereomap::cli {

inline void print_summary(const pipeline::RunSummary& s, const std::string& outdir) {
  std::printf("frames %ld (skipped %ld)%s, %.1f fps, %.2f objects/frame, %.0f bytes/frame in map.cd\n",
              s.frames, s.skipped, s.interrupted ? ", interrupted" : "", s.fps,
              s.objects_per_frame, s.bytes_per_frame);
  const auto frame = s.stages.find("frame");
  if (frame != s.stages.end()) {
    std::printf("per frame: mean %.2f ms, p50 %.2f ms, p99 %.2f ms (", frame->second.mean_ms,
                frame->second.p50_ms, frame->second.p99_ms);
    bool first = true;
    for (const char* stage : {"match", "floor", "hss", "meld", "labels", "planes", "project",
                              "rasterize", "grid"}) {
      auto it = s.stages.find(stage);
      if (it == s.stages.end()) continue;
      std::printf("%s%s %.2f", first ? "" : ", ", stage, it->second.mean_ms);
      first = false;
    }
    std::printf(")\n");
  }
  std::printf("wrote %s/{map.cd,map.pgm,map.yaml,detections.pgm,map.png,summary.json}%s\n",
              outdir.c_str(), s.sonar ? " and sonar.sd, sonar.pgm" : "");
}

}  // namespace stereomap::cli
