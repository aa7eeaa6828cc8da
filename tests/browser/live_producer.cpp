// Test-only stand-in for `stereomap run --serve`: a producer that writes map.cd frame by frame
// and pushes the same frames into a viewer::LiveChannel served by viewer::Server, on commands
// read from stdin, so that the browser test decides when each frame appears.
//
//   viewer_live_producer OUTDIR [RING_FRAMES]   (RING_FRAMES: LiveChannelOptions::max_buffered_frames)
// prints "PORT <n>" once serving, then reads lines:
//   push N   append N frames (see frame_for) to OUTDIR/map.cd, flush, push them; prints "PUSHED <total>"
//   fov      set the camera field of view (yaw 0, 60°, 1500 mm); prints "FOV"
//   close    end the run (pages get `end`); prints "CLOSED"
// and stops at end of input.
//
// Frame k: robot at cell (k, 0) heading 0°, one object at 800 mm with cells (k, 8) p 0.6000 and
// (k, 9) p 0.9000, and the cells (k, 1) … (k, 7) seen free (its #free line). Every third frame
// (k % 3 == 2) has no object and sees nothing free instead. map.cd is written by io's writer, as
// a run writes it, and the channel is given the same frame and misses.

#include <iostream>
#include <string>
#include <vector>

#include "stereomap/core/image.h"
#include "stereomap/io/plane_data.h"
#include "stereomap/io/thumbnail.h"
#include "stereomap/viewer/live_channel.h"
#include "stereomap/viewer/server.h"

namespace {

using stereomap::io::CdFrame;
using stereomap::mapping::CellIndex;

CdFrame frame_for(int k) {
  CdFrame f;
  f.robot_x = k;
  f.robot_y = 0;
  f.robot_theta_deg = 0;
  if (k % 3 != 2) f.objects.push_back({1, 800, {{k, 8, 0.6}, {k, 9, 0.9}}});
  return f;
}

std::vector<CellIndex> misses_for(int k) {
  std::vector<CellIndex> misses;
  if (k % 3 != 2) {
    for (int y = 1; y < 8; ++y) misses.push_back({k, y});
  }
  return misses;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: viewer_live_producer OUTDIR [RING_FRAMES]\n";
    return 2;
  }
  const std::string outdir = argv[1];
  auto cd = stereomap::io::PlaneDataWriter::create(outdir + "/map.cd", 100);
  if (!cd) {
    std::cerr << cd.status().message() << "\n";
    return 2;
  }
  stereomap::viewer::LiveChannelOptions live_options;
  if (argc == 3) live_options.max_buffered_frames = std::stoi(argv[2]);
  auto live = stereomap::viewer::LiveChannel::create(live_options);
  if (!live) {
    std::cerr << live.status().message() << "\n";
    return 2;
  }
  stereomap::viewer::ServerOptions options;
  options.outdir = outdir;
  options.port = 0;
  auto server = stereomap::viewer::Server::start(options, *live);
  if (!server) {
    std::cerr << server.status().message() << "\n";
    return 2;
  }
  std::cout << "PORT " << (*server)->port() << std::endl;
  int pushed = 0;
  std::string command;
  while (std::cin >> command) {
    if (command == "push") {
      int n = 0;
      std::cin >> n;
      for (int k = 0; k < n; ++k, ++pushed) {
        const CdFrame f = frame_for(pushed);
        const std::vector<CellIndex> misses = misses_for(pushed);
        // map.cd has the frame (written and flushed) before the page is told about it.
        if (auto st = cd->write(f, &misses); !st) {
          std::cerr << st.message() << "\n";
          return 2;
        }
        (*live)->push_frame(f, &misses);
        // A left image whose width tells the test which frame it shows.
        stereomap::Image<std::uint8_t> left(64 + pushed, 48, static_cast<std::uint8_t>(pushed * 20));
        (*live)->set_left_image_png(stereomap::io::encode_thumbnail(left, {}).value());
        stereomap::Image<std::uint8_t> disparity(32, 24, 5);
        (*live)->set_disparity_png(
            stereomap::io::encode_thumbnail(disparity, {.gain = 255.0 / 20}).value());
      }
      std::cout << "PUSHED " << pushed << std::endl;
    } else if (command == "fov") {
      (*live)->set_camera_fov({0.0, 60.0, 1500.0});
      std::cout << "FOV" << std::endl;
    } else if (command == "close") {
      (*live)->close();
      std::cout << "CLOSED" << std::endl;
    } else {
      std::cerr << "viewer_live_producer: unknown command " << command << "\n";
      return 2;
    }
  }
  (*server)->stop();
  return 0;
}
