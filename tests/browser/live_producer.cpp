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
// (k, 9) p 0.9000. Every third frame (k % 3 == 2) has no object instead.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "stereomap/core/image.h"
#include "stereomap/viewer/live_channel.h"
#include "stereomap/viewer/server.h"
#include "stereomap/io/thumbnail.h"

namespace {

using stereomap::viewer::LiveFrame;

LiveFrame frame_for(int k) {
  LiveFrame f;
  f.robot_x = k;
  f.robot_y = 0;
  f.theta_deg = 0;
  if (k % 3 != 2) f.objects.push_back({800, {{k, 8, 0.6f}, {k, 9, 0.9f}}});
  return f;
}

// The .cd text of a frame, as contracts.md specifies it.
std::string cd_text(const LiveFrame& f) {
  const std::string pose = std::to_string(f.robot_x) + " " + std::to_string(f.robot_y) + " " +
                           std::to_string(f.theta_deg) + " ";
  if (f.objects.empty()) return pose + "-1 -1\n\n";
  std::string out;
  for (std::size_t o = 0; o < f.objects.size(); ++o) {
    out += pose + std::to_string(o + 1) + " " + std::to_string(f.objects[o].distance_mm) + "\n";
    for (const auto& c : f.objects[o].cells) {
      char p[16];
      std::snprintf(p, sizeof p, "%.4f", static_cast<double>(c.probability));
      out += std::to_string(c.x) + " " + std::to_string(c.y) + " " + p + ";";
    }
    out += "\n\n";
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: viewer_live_producer OUTDIR [RING_FRAMES]\n";
    return 2;
  }
  const std::string outdir = argv[1];
  std::ofstream cd(outdir + "/map.cd", std::ios::binary | std::ios::trunc);
  cd << "# stereomap-cd 1 resolution_mm=100 units: robot x y in cells, theta in whole degrees "
        "0-359, distance in mm\n";
  cd.flush();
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
        const LiveFrame f = frame_for(pushed);
        cd << cd_text(f);
        cd.flush();  // map.cd has the frame before the page is told about it
        (*live)->push_frame(f);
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
