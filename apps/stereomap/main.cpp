// The `stereomap` command line: parses arguments, calls the library, turns a failed Status into
// one line on stderr and exit code 2.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>

#include <CLI/CLI.hpp>
#include <new>
#include <opencv2/core/utils/logger.hpp>

#include "apps/stereomap/command.h"

namespace stereomap::cli {

std::vector<CommandSpec>& command_registry() {
  static std::vector<CommandSpec> registry;
  return registry;
}

int& exit_code_for_success() {
  static int code = kExitOk;
  return code;
}

namespace {

// " with INPUT …": the subcommand's positional arguments, to name what it was working on.
std::string inputs_of(const CLI::App& sub) {
  std::string out;
  for (const CLI::Option* o : sub.get_options()) {
    if (!o->get_positional()) continue;
    for (const std::string& v : o->results()) out += (out.empty() ? " with " : " ") + v;
  }
  return out;
}

// One line, no help dump: CLI11's messages already name the option and the rule.
int report_parse_error(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
    std::cout << app.help();
    return kExitOk;
  }
  std::string msg = e.what();
  std::replace(msg.begin(), msg.end(), '\n', ' ');
  // Name the subcommand the error belongs to, as run errors do.
  std::string where = "stereomap";
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (sub->parsed()) where += " " + sub->get_name();
  }
  std::cerr << where << ": " << msg << " (see --help)\n";
  return kExitError;
}

}  // namespace

int run_main(int argc, char** argv) {
  // OpenCV's own log lines (its video back ends' warnings, say) would come before ours: errors
  // reach the user as one line, ours, naming the file (image decoders: stereomap/io/images.cpp).
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  // FFmpeg (OpenCV's video back end for files) logs through its own av_log, at error level by
  // default: "[avi @ 0x…] Something went wrong during header parsing…" before our line. Quiet
  // (AV_LOG_QUIET), unless the user asks for its log. GStreamer is never loaded: files open
  // with CAP_FFMPEG, cameras with CAP_V4L2 (stereomap/io/video_source.cpp).
  ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", /*overwrite=*/0);
  CLI::App app{"stereomap: 2D maps from a stereo camera in real time"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "stereomap 0.1.0");
  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (const auto& spec : registry) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.summary);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Help for a subcommand is printed by that subcommand's own help formatter.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      return app.exit(e);
    }
    return report_parse_error(app, e);
  }
  for (auto& [sub, runner] : runners) {
    if (!sub->parsed()) continue;
    Status st;
    try {
      st = runner();
    } catch (const std::bad_alloc&) {
      // Limits (docs/formats.md#limits) stop what inputs can ask for; this is what is left.
      st = Status::error("out of memory" + inputs_of(*sub) +
                         ": the input asks for more memory than this machine has");
    } catch (const std::exception& e) {
      st = Status::error(std::string("internal error: ") + e.what());
    }
    if (!st) {
      std::string msg = st.message();
      std::replace(msg.begin(), msg.end(), '\n', ' ');
      std::cerr << "stereomap " << sub->get_name() << ": " << msg << "\n";
      return kExitError;
    }
    return exit_code_for_success();
  }
  return kExitError;
}

}  // namespace stereomap::cli

int main(int argc, char** argv) { return stereomap::cli::run_main(argc, argv); }
