#pragma once

#include <string>
#include <string_view>

#include "engine/job/job.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// The first line of every key text: its encoding's name and version (a new version when the
// encoding changes, so no old key can match a new result).
inline constexpr std::string_view kCanonicalKeyFormat = "probebake.key/5";

// The canonical field-by-field encoding of everything that decides the output, and its SHA-256
// (README, "Cache key"). `job` is the job as requested, before Resolve(): Bake() keys that, so a
// cache finds a result from the input bytes' digest without decoding the probe. An empty
// `identity.kernel_digest` means no OpenCL device (profile defaults resolve to `reference`).
std::string CanonicalKeyText(const Job& job, const std::string& probe_digest,
                             const EngineIdentity& identity);

}  // namespace probebake::engine
