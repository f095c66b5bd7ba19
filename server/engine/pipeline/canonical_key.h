#pragma once

#include <string>

#include "engine/job/job.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// The canonical field-by-field encoding of everything that decides the output, and its SHA-256
// (README, "Cache key"). `job` is the job as requested, before Resolve(): Bake() keys that, so a
// cache finds a result from the input bytes' digest without decoding the probe. An empty
// `identity.kernel_digest` means no OpenCL device (profile defaults resolve to `reference`).
std::string CanonicalKeyText(const Job& job, const std::string& probe_digest,
                             const EngineIdentity& identity);

}  // namespace probebake::engine
