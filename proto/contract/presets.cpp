#include "contract/presets.h"

#include "contract/spec_json.h"

namespace probebake::contract {

namespace {

// One line per preset for `probebake presets` (the chains themselves are the files'; README,
// "Presets", says what each is for). A file without a line here is listed with none, which
// tests/unit/presets_test.cpp refuses.
std::string_view Describe(std::string_view name) {
  if (name == "default") {
    return "irradiance 32, SH order 3, GGX roughness 0 to 1 in steps of 0.25 (sizes derived), half";
  }
  if (name == "filament") {
    return "Filament / cmgen: SH order 3, GGX chain of the \"filament\" LOD mapping from 256, KTX2";
  }
  if (name == "ue4") {
    return "Unreal: SH order 3, GGX chain of UE4's LOD mapping from 128 to 1x1, DDS";
  }
  if (name == "phong") {
    return "the Phong talk: irradiance 32, Phong chain of the \"talk\" mapping from 128 to 1x1";
  }
  if (name == "web") {
    return "web and mobile: SH order 3, GGX roughness 0, 0.25, 0.5, 1 (64..8), half, glTF";
  }
  return "";
}

}  // namespace

std::vector<Preset> Presets() {
  std::vector<Preset> out;
  for (const PresetText& p : EmbeddedPresetTexts())
    out.push_back({p.name, Describe(p.name), p.json});
  return out;
}

const PresetText* FindPreset(std::string_view name) {
  for (const PresetText& p : EmbeddedPresetTexts())
    if (p.name == name) return &p;
  return nullptr;
}

std::string PresetNames() {
  std::string s;
  for (const PresetText& p : EmbeddedPresetTexts())
    s += (s.empty() ? "" : ", ") + std::string(p.name);
  return s;
}

v1::BakeSpec PresetSpec(std::string_view name) {
  const PresetText* p = FindPreset(name);
  if (!p) {
    throw BadInputError("--preset: unknown preset \"" + std::string(name) +
                        "\" (presets: " + PresetNames() + ")");
  }
  try {
    return ParseSpecJson(std::string(p->json));
  } catch (const BadInputError& e) {
    throw BadInputError("preset " + std::string(name) + ": " + e.what());
  }
}

}  // namespace probebake::contract
