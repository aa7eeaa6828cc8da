// `stereomap view OUTDIR [--port P] [--bind ADDR] [--open]`: serves the map viewer page and the
// files of a run's output folder until Ctrl-C (or SIGTERM), then exits 0.

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <iostream>
#include <memory>
#include <string>

#include "apps/stereomap/command.h"
#include "stereomap/viewer/server.h"
#include "stereomap/viewer/url_paths.h"

extern char** environ;

namespace stereomap::cli {
namespace {

struct ViewArgs {
  std::string outdir;
  int port = 8080;
  std::string bind = "127.0.0.1";
  bool open = false;
};

// Starts the desktop's browser on `url` without waiting for it; the child gets an empty signal
// mask (ours blocks SIGINT for sigwait) so that it behaves normally.
pid_t open_browser(const std::string& url) {
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::string program = "xdg-open";
  char* argv[] = {program.data(), const_cast<char*>(url.c_str()), nullptr};
  pid_t pid = -1;
  if (posix_spawnp(&pid, program.c_str(), nullptr, &attr, argv, environ) != 0) pid = -1;
  posix_spawnattr_destroy(&attr);
  return pid;
}

Status run_view(const ViewArgs& args) {
  // Block the stop signals before the server starts its threads (they inherit the mask), so that
  // only sigwait() below sees them and the server is stopped from an ordinary thread.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigset_t previous;
  pthread_sigmask(SIG_BLOCK, &stop_signals, &previous);

  viewer::ServerOptions options;
  options.outdir = args.outdir;
  options.port = args.port;
  options.bind_address = args.bind;
  auto server = viewer::Server::start(options);
  if (!server) {
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    return server.status();
  }
  if (!viewer::is_loopback_address(args.bind)) {
    std::cerr << "stereomap view: warning: --bind " << args.bind
              << " is not a loopback address: anyone who can reach this machine on port "
              << (*server)->port() << " can read " << (*server)->outdir().string() << "\n";
  }
  std::cout << "stereomap view: serving " << (*server)->outdir().string() << " at "
            << (*server)->url() << " (Ctrl-C to stop)" << std::endl;
  pid_t browser = -1;
  if (args.open) {
    browser = open_browser((*server)->url());
    if (browser < 0) {
      std::cerr << "stereomap view: could not start xdg-open; open " << (*server)->url()
                << " in a browser\n";
    }
  }
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  (*server)->stop();
  if (browser > 0) waitpid(browser, nullptr, WNOHANG);
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  std::cout << "stereomap view: stopped" << std::endl;
  return Status::ok();
}

const CommandSpec kViewCommand{
    "view",
    "Serve the map viewer for a run's output folder (http://127.0.0.1:8080/ by default)",
    [](CLI::App& sub) -> Runner {
      auto args = std::make_shared<ViewArgs>();
      sub.add_option("OUTDIR", args->outdir, "Output folder of `stereomap run` (map.cd, map.pgm, ...)")->type_name("DIR")
          ->required();
      sub.add_option("--port", args->port, "TCP port; 0 picks a free one")
          ->capture_default_str()
          ->check(CLI::Range(0, 65535));
      sub.add_option("--bind", args->bind,
                     "Address to listen on; anything but a loopback address is reachable from "
                     "other machines (a warning is printed)")->type_name("ADDRESS")
          ->capture_default_str();
      sub.add_flag("--open", args->open, "Open the page in the desktop's browser (xdg-open)");
      return [args] { return run_view(*args); };
    }};

STEREOMAP_REGISTER_COMMAND(kViewCommand);

}  // namespace
}  // namespace stereomap::cli
