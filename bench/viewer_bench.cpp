// What live mode costs the mapping run per frame: LiveChannel::push_frame with and without
// pages reading, the formatting of its event text, and the PNG thumbnail. Frames like the
// thesis's corridor: 3 objects of 20 cells (about 800 bytes of .cd).

#include <atomic>
#include <chrono>
#include <thread>

#include <benchmark/benchmark.h>

#include "stereomap/viewer/live_channel.h"
#include "stereomap/io/thumbnail.h"

namespace {

using namespace stereomap;
using namespace stereomap::viewer;

io::CdFrame corridor_frame(int k) {
  io::CdFrame f;
  f.robot_x = k % 100;
  f.robot_y = 3;
  f.robot_theta_deg = 90;
  for (int o = 0; o < 3; ++o) {
    io::CdObject object{o + 1, 1200 + 300 * o, {}};
    for (int c = 0; c < 20; ++c) object.cells.push_back({c - 10, 20 + o, 0.5 + 0.01 * c});
    f.objects.push_back(std::move(object));
  }
  return f;
}

// A frame event's text: the frame's .cd text (io::format_cd_frame, as map.cd's writer formats
// it) in SSE `data:` lines.
void BM_FrameEventText(benchmark::State& state) {
  const io::CdFrame f = corridor_frame(7);
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string s = sse_data_lines(frame_event_data(f, nullptr));
    bytes = s.size();
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_FrameEventText);

// push_frame with 0 or N streams waiting on the channel (each on its own thread, reading as a
// page's connection would). The ring is the default 4096 frames, so eviction is included.
void BM_PushFrame(benchmark::State& state) {
  const int streams = static_cast<int>(state.range(0));
  auto channel = LiveChannel::create({}).value();
  std::atomic<bool> stop{false};
  std::vector<std::thread> readers;
  for (int s = 0; s < streams; ++s) {
    readers.emplace_back([&] {
      auto sub = channel->subscribe(std::nullopt);
      std::string out;
      while (!stop) {
        out.clear();
        sub->next(std::chrono::milliseconds(20), out);
      }
    });
  }
  const io::CdFrame f = corridor_frame(7);
  for (auto _ : state) benchmark::DoNotOptimize(channel->push_frame(f));
  stop = true;
  for (auto& t : readers) t.join();
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PushFrame)->Arg(0)->Arg(1)->Arg(4)->UseRealTime();

void BM_EncodePngThumbnail(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = width * 3 / 4;
  Image<std::uint8_t> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image(x, y) = static_cast<std::uint8_t>((x * 7 + y * 13) & 0xff);
  }
  for (auto _ : state) {
    auto png = io::encode_thumbnail(image.view(), {});
    benchmark::DoNotOptimize(png);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EncodePngThumbnail)->Arg(320)->Arg(640);

}  // namespace

BENCHMARK_MAIN();
