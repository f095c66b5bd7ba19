// The job spec's JSON form (protobuf's JSON mapping of probebake.v1.BakeSpec), read and printed
// the same way by both ends: unknown fields are errors.
#pragma once

#include <optional>
#include <string>

#include "contract/errors.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::contract {

// Throws BadInputError("spec: <what the parser said>"), and for a key given twice in one object
// BadInputError("spec: <path of the key>: the key is given twice").
v1::BakeSpec ParseSpecJson(const std::string& json);

// The path ("specular.levels[].size") of the first key given twice in one object of `json`, or
// nullopt (also for text that does not parse: the spec parser reports that).
std::optional<std::string> FirstDuplicateKey(const std::string& json);

// The spec in JSON with the proto field names (what manifests and reports record).
std::string SpecToJson(const v1::BakeSpec& spec);

}  // namespace probebake::contract
