// `stereomap config [--preset NAME | --config FILE] [--set KEY=VALUE]...`: the settings a run
// would use, as JSON in the form of summary.json's `settings` (which `run --config` reads).
// `stereomap config --keys [--json]`: every configuration key with its type, unit, range,
// default and meaning, from the keys' declarations; docs/configuration.md's table is this output.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "apps/stereomap/command.h"
#include "apps/stereomap/config_option.h"
#include "apps/stereomap/preset_option.h"
#include "stereomap/pipeline/config.h"

namespace stereomap::cli {
namespace {

struct ConfigArgs {
  bool keys = false;
  bool json = false;
  std::string config;
  std::string preset;
  std::vector<std::string> sets;
};

Status print_keys(bool json) {
  if (!json) {
    std::fputs(pipeline::key_table_markdown().c_str(), stdout);
    return Status::ok();
  }
  nlohmann::json j = nlohmann::json::array();
  for (const pipeline::KeyDoc& k : pipeline::key_docs()) j.push_back(to_json(k));
  std::printf("%s\n", j.dump(2).c_str());
  return Status::ok();
}

// The settings with only the mount overrides the configuration makes (the input supplies the
// rest of the mount when it runs).
Status print_settings(const ConfigArgs& a) {
  auto c = configure(a.config, a.preset, a.sets);
  if (!c) return c.status();
  nlohmann::json j = to_json(*c, pipeline::effective_mount(*c, Mount{}));
  const std::pair<const char*, const std::optional<double>*> mount[] = {
      {"yaw_deg", &c->mount_yaw_deg}, {"offset_x_mm", &c->mount_offset_x_mm},
      {"offset_y_mm", &c->mount_offset_y_mm}, {"height_mm", &c->mount_height_mm},
      {"tilt_deg", &c->mount_tilt_deg}};
  for (const auto& [key, value] : mount) {
    if (!*value) j["mount"].erase(key);
  }
  if (j["mount"].empty()) j.erase("mount");
  std::printf("%s\n", j.dump(2).c_str());
  return Status::ok();
}

const CommandSpec kConfigCommand{
    "config", "Show the settings a run would use, or list every configuration key",
    [](CLI::App& sub) -> Runner {
      auto a = std::make_shared<ConfigArgs>();
      CLI::Option* keys = sub.add_flag(
          "--keys", a->keys, "List every key: type, unit, range, default, meaning (Markdown)");
      sub.add_flag("--json", a->json, "With --keys: one JSON array")->needs(keys);
      sub.add_option("--config", a->config, "YAML config (docs/configuration.md)")
          ->type_name("FILE")
          ->excludes(keys);
      add_preset_option(sub, a->preset,
                        "default | thesis-corridor | thesis-lowlight | thesis-open-area")
          ->excludes(keys);
      add_set_option(sub, a->sets)->excludes(keys);
      return [a]() -> Status { return a->keys ? print_keys(a->json) : print_settings(*a); };
    }};

STEREOMAP_REGISTER_COMMAND(kConfigCommand);

}  // namespace
}  // namespace stereomap::cli
