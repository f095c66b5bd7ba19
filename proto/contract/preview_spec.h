// The spec a preview bakes (`probebake preview`, `probebaked preview`; docs/runtime.md,
// "Preview"): the given spec with "preview": {} added when it has none, or, with no spec,
// kDefaultPreviewSpec: the default outputs with one GGX level per preview roughness column (so
// the preview's LOD lands on baked levels and its "bake" error is the filtering and lookup alone).
#pragma once

#include <string>

#include "contract/errors.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::contract {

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

// `spec_path`'s spec (kDefaultPreviewSpec for "") with a preview section. Throws BadInputError
// naming the file.
v1::BakeSpec PreviewSpec(const std::string& spec_path);

}  // namespace probebake::contract
