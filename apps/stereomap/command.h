#pragma once
// How subcommands plug into the `stereomap` binary: each cmd_*.cpp defines one CommandSpec and
// registers it with STEREOMAP_REGISTER_COMMAND, so adding a command touches only its own file and
// the source list in CMakeLists.txt.

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "stereomap/core/status.h"

namespace stereomap::cli {

/// Exit codes, documented in the README: 0 success, 2 bad input or option, 130 interrupted.
inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 2;
inline constexpr int kExitInterrupted = 130;

/// What a command does once its options are parsed.
using Runner = std::function<Status()>;

struct CommandSpec {
  std::string name;
  std::string summary;
  /// Adds the command's options to `sub` (bound to variables the runner captures) and returns
  /// the runner.
  std::function<Runner(CLI::App& sub)> setup;
};

std::vector<CommandSpec>& command_registry();

/// A command that succeeded in part (e.g. `run` stopped by Ctrl-C after writing what it had)
/// sets the exit code main returns for an ok Status; 0 when left alone.
int& exit_code_for_success();

struct CommandRegistrar {
  explicit CommandRegistrar(CommandSpec spec) { command_registry().push_back(std::move(spec)); }
};

#define STEREOMAP_CONCAT_INNER(a, b) a##b
#define STEREOMAP_CONCAT(a, b) STEREOMAP_CONCAT_INNER(a, b)
#define STEREOMAP_REGISTER_COMMAND(spec)                                                 \
  static const ::stereomap::cli::CommandRegistrar STEREOMAP_CONCAT(stereomap_command_, \
                                                                   __LINE__){spec}

}  // namespace stereomap::cli
