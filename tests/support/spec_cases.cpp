#include "support/spec_cases.h"

#include <gtest/gtest.h>

#include "engine/base/errors.h"
#include "service/spec_convert.h"

namespace probebake::testing {

void ExpectSpecError(const std::string& json, const std::string& field) {
  try {
    (void)service::ToEngineJob(service::ParseSpecJson(json));
    ADD_FAILURE() << "accepted: " << json;
  } catch (const engine::EngineError& e) {
    EXPECT_EQ(e.code(), engine::ErrorCode::kInvalidSpec);
    EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << e.what();
  }
}

}  // namespace probebake::testing
