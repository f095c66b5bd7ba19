// Test helper for spec validation: a spec that the service's parser and checks must refuse.
#pragma once

#include <string>

namespace probebake::testing {

// Expects `json` to be refused by service::ParseSpecJson + ToEngineJob with kInvalidSpec and a
// message that starts with `field` (the field path the error must name).
void ExpectSpecError(const std::string& json, const std::string& field);

}  // namespace probebake::testing
