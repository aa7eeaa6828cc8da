#pragma once
// The configuration as `run` and `config show` take it from the command line: `--config FILE`
// or `--preset NAME` for the starting values, then `--set KEY=VALUE` (repeatable) for any key of
// docs/configuration.md, checked as the file reader checks it (type, range, rules between keys).

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "stereomap/core/status.h"
#include "stereomap/pipeline/config.h"

namespace stereomap::cli {

/// "--set KEY=…, RANGE" of a configuration key, from its declaration, for the help of a flag
/// that sets it.
inline std::string key_help(const std::string& key) {
  std::string help = "--set " + key + "=…";
  for (const pipeline::KeyDoc& k : pipeline::key_docs()) {
    if (k.key == key && !k.range.empty()) help += ", " + k.range;
  }
  return help;
}

inline CLI::Option* add_set_option(CLI::App& sub, std::vector<std::string>& target) {
  return sub
      .add_option("--set", target,
                  "Set one configuration key, as a config file would (docs/configuration.md; "
                  "`stereomap config --keys` lists them): --set matcher.sgm.p2=900 --set "
                  "floor.mode=off; after --config or --preset, in order")
      ->type_name("KEY=VALUE")
      ->take_all()
      ->allow_extra_args(false);
}

/// `--config` (when given, else the preset; "default" when neither), then `settings`.
/// A --preset that the config file contradicts is an error.
inline Expected<pipeline::PipelineConfig> configure(const std::string& config_path,
                                                   const std::string& preset_name,
                                                   const std::vector<std::string>& set_texts,
                                                   std::vector<pipeline::KeySetting> settings = {}) {
  std::vector<pipeline::KeySetting> all;
  for (const std::string& text : set_texts) {
    auto s = pipeline::parse_key_setting(text);
    if (!s) return s.status();
    all.push_back(*s);
  }
  all.insert(all.end(), settings.begin(), settings.end());
  if (!config_path.empty()) {
    auto c = pipeline::load_config(config_path, all);
    if (!c) return c.status();
    if (!preset_name.empty() && preset_name != c->preset) {
      return Status::error("--preset " + preset_name + ": the config file says preset " +
                           c->preset + "; give one or the other");
    }
    return c;
  }
  const std::string name = preset_name.empty() ? "default" : preset_name;
  return pipeline::parse_config("preset: " + name + "\n", "--preset " + name, all);
}

}  // namespace stereomap::cli
