// The result key of a bake from its inputs, without decoding the probe: SHA-256 of
// engine::CanonicalKeyText (README, "Cache key") over the job as requested and the probe digest
// of the input bytes (one file: SHA-256 of its bytes; six faces: SHA-256 of their hex digests
// in face order, as engine::LoadProbe / LoadProbeFaces compute it). Equals the manifest's "key".
#pragma once

#include <span>
#include <string>

#include "engine/bake.h"
#include "engine/job.h"

namespace probebake::cache {

// "sha256:<hex>" of the probe input, one file or six faces in face order.
std::string ProbeDigestOf(std::span<const std::span<const std::byte>> files);

// Six files with layout "auto" bake as "faces" (service/probe_input.h), and are keyed so.
std::string ResultKey(engine::Job job, std::span<const std::span<const std::byte>> files,
                      const engine::EngineIdentity& identity);

}  // namespace probebake::cache
