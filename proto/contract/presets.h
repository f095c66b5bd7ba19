// The spec presets of both command lines (`probebake bake --preset NAME`, `probebaked bake
// --preset NAME`, `probebake presets`; README, "Presets"): the files examples/presets/*.json,
// embedded at build time. "default" is the chain a bake without --spec or --preset runs.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "contract/errors.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::contract {

// The preset a bake without --spec or --preset runs.
inline constexpr std::string_view kDefaultPreset = "default";

// One embedded file: its name (file name without .json) and its JSON text.
struct PresetText {
  std::string_view name;
  std::string_view json;
};
// Every examples/presets/*.json, in file-name order (generated: cmake/EmbedPresetsScript.cmake).
std::span<const PresetText> EmbeddedPresetTexts();

struct Preset {
  std::string_view name;
  std::string_view description;  // one line: what the preset is for
  std::string_view json;
};
// The presets, in name order.
std::vector<Preset> Presets();

// The preset called `name`, or nullptr.
const PresetText* FindPreset(std::string_view name);

// The preset's spec, parsed as a spec file is (ParseSpecJson). Throws BadInputError for an unknown
// name, listing the known ones.
v1::BakeSpec PresetSpec(std::string_view name);

// The names, comma-separated ("default, filament, ...").
std::string PresetNames();

}  // namespace probebake::contract
