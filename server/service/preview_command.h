// `probebaked preview PROBE [--spec SPEC.json] --out DIR`: a bake with a preview section
// (docs/runtime.md). The spec is the given one with "preview": {} added when it has none, or,
// without --spec, kDefaultPreviewSpec: the default outputs with one GGX level per preview
// roughness column (so the preview's LOD lands on baked levels and its "bake" error is the
// filtering and lookup alone). Then exactly `probebaked bake`, cache included.
#pragma once

#include <string>

#include "service/bake_command.h"

namespace probebake::service {

inline constexpr const char* kDefaultPreviewSpec = R"({
  "irradiance": {"size": 32},
  "sh": {"order": 3},
  "specular": {"lobe": "ggx", "size": 128,
               "levels": [{"roughness": 0.0}, {"roughness": 0.25, "size": 64},
                          {"roughness": 0.4, "size": 32}, {"roughness": 0.55, "size": 16},
                          {"roughness": 0.7, "size": 16}, {"roughness": 0.85, "size": 8},
                          {"roughness": 1.0, "size": 8}]},
  "preview": {}
})";

// The spec text a preview bakes: `spec_path`'s JSON (or kDefaultPreviewSpec for "") with a
// "preview" object added if absent. Throws EngineError(kIo / kInvalidSpec) naming the file.
std::string PreviewSpecText(const std::string& spec_path);

// Writes PreviewSpecText to a private temporary file, runs RunBakeCommand with it, removes it.
int RunPreviewCommand(BakeCommandOptions options);

}  // namespace probebake::service
