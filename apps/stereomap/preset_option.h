#pragma once
// `--preset NAME` as every command takes it: the run presets' names (pipeline::preset_names()),
// one vocabulary across commands (docs/configuration.md#presets), and names of a command's own
// where it has more. A name a command took before (pipeline::resolve_preset_name) is accepted,
// rewritten to its current name, with one line on stderr.

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "stereomap/pipeline/config.h"

namespace stereomap::cli {

inline CLI::Option* add_preset_option(CLI::App& sub, std::string& target, const std::string& help,
                                      std::vector<std::string> own_names = {}) {
  std::vector<std::string> names = pipeline::preset_names();
  names.insert(names.end(), own_names.begin(), own_names.end());
  std::string listed;
  for (const std::string& n : names) listed += (listed.empty() ? "" : ",") + n;
  CLI::Validator known(
      [names, listed](std::string& value) -> std::string {
        if (std::find(names.begin(), names.end(), value) != names.end()) return "";
        const auto resolved = pipeline::resolve_preset_name(value);
        if (!resolved) return value + " not in {" + listed + "}";
        std::fprintf(stderr, "stereomap: %s\n", resolved->deprecation.c_str());
        value = resolved->name;
        return "";
      },
      "NAME");
  // transform, not check: CLI11 throws away what a check does to the value.
  return sub.add_option("--preset", target, help)->type_name("NAME")->transform(known);
}

}  // namespace stereomap::cli
