// The edge between the proto job spec and the engine: parse the JSON form with protobuf's JSON
// mapping, validate every field (errors name it), and convert to engine::Job.
#pragma once

#include <span>
#include <string>

#include "engine/job/job.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::service {

// Parses the JSON spec; unknown fields and type errors throw EngineError(kInvalidSpec).
v1::BakeSpec ParseSpecJson(const std::string& json);

// Validates ranges and enumerations and converts. Throws EngineError(kInvalidSpec) with a message
// that starts with the field path, e.g. "specular.levels[2].roughness: 1.5 is outside [0, 1]".
engine::Job ToEngineJob(const v1::BakeSpec& spec);

// The profiles `irradiance.profile` and `specular.profile` accept, in the order their errors
// list them (`probebake info` lists those a server can run; README, "The job spec").
std::span<const engine::Profile> IrradianceProfiles();
std::span<const engine::Profile> SpecularProfiles();

// The spec as JSON (proto field names), e.g. for logs and manifests.
std::string SpecToJson(const v1::BakeSpec& spec);

}  // namespace probebake::service
