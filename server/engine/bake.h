// The bake pipeline: a loaded probe and a job in, every requested output out, and the manifest
// (CONVENTIONS.md, "The manifest") that describes them. Only requested outputs are computed.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/cubemap.h"
#include "engine/executor.h"
#include "engine/job.h"
#include "engine/probe.h"
#include "engine/sh.h"

namespace probebake::engine {

inline constexpr const char* kEngineVersion = "0.1.0";

// What besides the job decides the output bytes (all of it goes into the cache key).
struct EngineIdentity {
  std::string engine_version = kEngineVersion;
  std::string kernel_digest;   // SHA-256 over the embedded kernel sources ("" without OpenCL)
  std::string build_options;   // OpenCL program build options
  std::string device;          // OpenCL device name
  std::string driver;          // OpenCL driver version
};

struct SpecularLevelResult {
  CubeMap cube;
  LevelKernel kernel;
};

struct BakeResult {
  Job job;  // resolved
  std::string probe_digest;
  Layout layout = Layout::kAuto;
  int probe_width = 0;
  int probe_height = 0;
  int face_size = 0;
  SanitizeStats sanitized;
  std::optional<CubeMap> irradiance;
  std::optional<ShCoefficients> sh;
  std::vector<SpecularLevelResult> specular;
  std::map<std::string, double> timings_ms;
  std::string key;
};

// Everything a bake runs on, created once per process by the composition root and passed in.
struct EngineContext {
  Executor& executor;
  EngineIdentity identity;
};

// Resolves `job` against the probe and bakes it. Throws EngineError.
BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control);

// The canonical field-by-field encoding of everything that decides the output, and its SHA-256
// (README, "Cache key"). `job` must be resolved.
std::string CanonicalKeyText(const Job& job, const std::string& probe_digest,
                             const EngineIdentity& identity);

// Writes every output file and manifest.json into `dir` (which must exist) and returns the
// manifest. Throws EngineError(kIo).
nlohmann::json WriteBakeOutputs(const BakeResult& result, const std::string& dir);

}  // namespace probebake::engine
