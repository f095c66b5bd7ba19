// The job spec's JSON form (protobuf's JSON mapping of probebake.v1.BakeSpec), read and printed
// the same way by both ends. Read strictly: RFC 8259 JSON (no trailing commas, no comments), each
// key once per object, every value of its field's JSON type (a number for a number field, except
// that 64-bit integers may also be decimal strings, as proto3's JSON mapping writes them), and
// unknown fields are errors that name the closest known field.
#pragma once

#include <google/protobuf/message.h>

#include <optional>
#include <string>
#include <vector>

#include "contract/errors.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::contract {

// The deepest nesting of objects and lists a spec or batch file may have (the top object is level
// 1; no field is deeper than 5). Deeper text is refused before it is read further.
inline constexpr std::size_t kMaxJsonDepth = 32;

// Throws BadInputError("spec: <path>: <what is wrong>"): a key given twice in one object
// ("spec: irradiance.size: the key is given twice"), text that is not JSON (with its line and
// column; a number too large for a double is not JSON either), nesting deeper than kMaxJsonDepth, a
// value of the wrong JSON type ("spec: irradiance.size: a number is expected, not a string
// (\"32\")"), an unknown field ("spec: irradiance.szie: unknown field; did you mean
// \"size\"?").
v1::BakeSpec ParseSpecJson(const std::string& json);

// The same strict reading of any message's JSON form (the batch file's too); `what` starts every
// message ("spec", "batch").
void ParseJsonStrictly(const std::string& json, google::protobuf::Message& message,
                       const std::string& what);

// The path ("specular.levels[].size") of the first key given twice in one object of `json`, or
// nullopt (also for text that does not parse: the spec parser reports that).
std::optional<std::string> FirstDuplicateKey(const std::string& json);

// The name of `known` closest to `name` by edit distance (docs/CONVENTIONS.md, "The job spec"),
// when it is at most two edits and at most a third of the longer name's letters away; else nullopt.
std::optional<std::string> ClosestName(const std::string& name,
                                       const std::vector<std::string>& known);

// The spec in JSON with the proto field names (what manifests and reports record).
std::string SpecToJson(const v1::BakeSpec& spec);

}  // namespace probebake::contract
