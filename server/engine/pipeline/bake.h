// The bake pipeline: a loaded probe and a job in, every requested output out, and the manifest
// (CONVENTIONS.md, "The manifest") that describes them. Only requested outputs are computed.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/base/output_files.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"
#include "engine/pipeline/canonical_key.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// Resolves `job` against the probe and bakes it. Throws EngineError.
BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control);

// Every output file of a bake, manifest.json last added, in memory with their digests.
struct BakeOutputs {
  OutputFiles files;
  nlohmann::json manifest;  // the parsed form of files' manifest.json
};

// Encodes every output `result.job` asks for and the manifest; `control` (may be null) is checked
// while the cube files are encoded. Throws EngineError.
BakeOutputs EncodeBakeOutputs(const BakeResult& result, JobControl* control = nullptr);

// EncodeBakeOutputs written into `dir` (which must exist); returns the manifest. Throws
// EngineError(kIo).
nlohmann::json WriteBakeOutputs(const BakeResult& result, const std::string& dir);

}  // namespace probebake::engine
