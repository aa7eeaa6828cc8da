// The `stereomap` command line: parses arguments, calls the library, turns a failed Status into
// one line on stderr and exit code 2.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <vector>
#include <string_view>
#include <string>

#include <CLI/CLI.hpp>
#include <new>
#include <opencv2/core/utils/logger.hpp>

#include "apps/stereomap/cli_docs.h"
#include "apps/stereomap/command.h"
#include "stereomap/core/stderr_lock.h"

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

// Edit distance with adjacent swaps as one edit (optimal string alignment), for "did you
// mean": 'rnu' is one swap from 'run' but two edits from 'ros' as well, which plain Levenshtein
// counts alike.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1,
                          d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

// " (did you mean 'X'?)" for the nearest candidate within a third of the word (at least two
// edits), else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string* best = nullptr;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) best = &c, best_distance = d;
  }
  return best ? " (did you mean '" + *best + "'?)" : "";
}

std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  }
  return names;
}

// What a word the parser did not take means: an option of `app` misspelt, or an argument too
// many.
std::string unexpected(const CLI::App& app, std::string word) {
  if (word.size() > 1 && word[0] == '-') {
    word = word.substr(0, word.find('='));
    return "unknown option '" + word + "'" + did_you_mean(word, option_names(app));
  }
  return "unexpected argument '" + word + "'";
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
    if (!sub->parsed()) continue;
    where += " " + sub->get_name();
    // CLI11: "The following argument was not expected: --prot"; say what it likely meant.
    const std::vector<std::string> left = sub->remaining();
    if (dynamic_cast<const CLI::ExtrasError*>(&e) != nullptr && !left.empty()) {
      msg = unexpected(*sub, left.front());
    }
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
  CLI::App app{"stereomap: 2D maps from a stereo camera in real time", "stereomap"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "stereomap " STEREOMAP_VERSION);
  app.footer("`stereomap help COMMAND` shows a command's options; `stereomap man` prints the man "
             "page and `stereomap completion bash|zsh` a completion script, both made from "
             "these options.");
  auto& registry = command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const CommandSpec& a, const CommandSpec& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (const auto& spec : registry) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.summary);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  // The first word: a command (or `help [COMMAND]`), or one of the top level's own options.
  std::vector<std::string> commands;
  for (const auto& spec : registry) commands.push_back(spec.name);
  const std::string first = argc > 1 ? argv[1] : "";
  std::vector<char*> args(argv, argv + argc);
  // The man page and the completion scripts, from the options just declared (cli_docs.h).
  if (first == "man" && argc == 2) {
    std::cout << man_page(app);
    return kExitOk;
  }
  if (first == "completion") {
    const std::string shell = argc == 3 ? argv[2] : "";
    if (shell == "bash" || shell == "zsh") {
      std::cout << (shell == "bash" ? bash_completion(app) : zsh_completion(app));
      return kExitOk;
    }
    std::cerr << "stereomap completion: give one shell, bash or zsh"
              << (shell.empty() ? std::string() : " (not '" + shell + "')") << "\n";
    return kExitError;
  }
  if (first == "help") {
    // `help COMMAND` is `COMMAND --help`; `help` alone the top level's help.
    const std::string topic = argc > 2 ? argv[2] : "";
    if (std::find(commands.begin(), commands.end(), topic) == commands.end()) {
      if (topic.empty()) {
        std::cout << app.help();
        return kExitOk;
      }
      std::cerr << "stereomap help: unknown command '" << topic << "'"
                << did_you_mean(topic, commands) << "\n";
      return kExitError;
    }
    static char help_flag[] = "--help";
    args = {argv[0], argv[2], help_flag};
  }
  if (first.empty()) {
    std::string list;
    for (const std::string& c : commands) list += (list.empty() ? "" : ", ") + c;
    std::cerr << "stereomap: a command is required: " << list << " (see --help)\n";
    return kExitError;
  }
  if (first != "help" && first[0] != '-' &&
      std::find(commands.begin(), commands.end(), first) == commands.end()) {
    std::cerr << "stereomap: unknown command '" << first << "'" << did_you_mean(first, commands)
              << " (see --help)\n";
    return kExitError;
  }
  if (first[0] == '-' && first != "-h" && first != "--help" && first != "--version") {
    std::cerr << "stereomap: " << unexpected(app, first) << " (see --help)\n";
    return kExitError;
  }
  try {
    app.parse(static_cast<int>(args.size()), args.data());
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
      // Locked: a frame reader `run` left running may be decoding with fd 2 captured.
      print_stderr_line("stereomap " + sub->get_name() + ": " + msg);
      return kExitError;
    }
    return exit_code_for_success();
  }
  return kExitError;
}

}  // namespace stereomap::cli

int main(int argc, char** argv) { return stereomap::cli::run_main(argc, argv); }
