// The bake pipeline: a loaded probe and a job in, every requested output out, and the manifest
// (CONVENTIONS.md, "The manifest") that describes them. Only requested outputs are computed.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/cubemap.h"
#include "engine/executor.h"
#include "engine/job.h"
#include "engine/lut.h"
#include "engine/preview.h"
#include "engine/probe.h"
#include "engine/sh.h"

namespace probebake::engine {

namespace opencl {
class Runtime;
}
struct SceneBakeExtras;  // engine/plan_bake.h

inline constexpr const char* kEngineVersion = "0.3.0";

// What besides the job decides the output bytes (all of it goes into the cache key).
struct EngineIdentity {
  std::string engine_version = kEngineVersion;
  std::string kernel_digest;   // SHA-256 over the embedded kernel sources ("" without OpenCL)
  std::string build_options;   // OpenCL program build options
  std::string device;          // OpenCL device name
  std::string driver;          // OpenCL driver version
};

// How far an approximate output is from the reference, as the manifest reports it
// (`error_estimate`): measured on this bake where `samples` > 0, else the profile's documented
// bound (from the unit tests and the benchmark on the probes).
struct ErrorEstimate {
  std::string metric = "relative_rms";  // sqrt(sum (out - ref)^2 / sum ref^2) over sampled RGB
  std::optional<double> value;          // measured on this bake
  std::optional<double> max_texel;      // largest per-texel sqrt(sum_c (out-ref)^2 / sum_c ref^2)
  int samples = 0;                      // output texels measured
  std::string against;                  // what `ref` is
  double bound = 0.0;                   // documented bound of the profile
  std::string bound_source;             // where the bound is established
};

// The texels an error estimate samples: `count` of the 6 size^2 texels of a cube from a fixed
// generator seeded by the size (the same bake gives the same manifest).
std::vector<std::size_t> ErrorSampleTexels(int size, int count);

// Fills `e.samples`, `e.value` and `e.max_texel` from the sampled `texels` of `out` and their
// reference values `ref` (same order).
void ScoreSampledTexels(const CubeMap& out, const std::vector<std::size_t>& texels,
                        const std::vector<std::array<double, 3>>& ref, ErrorEstimate& e);

struct SpecularLevelResult {
  CubeMap cube;
  LevelKernel kernel;
  std::optional<ErrorEstimate> error_estimate;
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
  std::optional<ErrorEstimate> irradiance_error;
  std::optional<ShCoefficients> sh;
  std::optional<ErrorEstimate> sh_error;
  std::vector<SpecularLevelResult> specular;
  std::map<std::string, double> timings_ms;
  std::string key;
  std::shared_ptr<const SceneBakeExtras> scene;  // set for a scene job (engine/plan_bake.h)
  std::optional<PreviewResult> preview;  // set when the job has a preview (engine/preview.h)
};

// Everything a bake runs on, created once per process by the composition root and passed in.
// `opencl` = nullptr: the CPU reference only (profile defaults resolve to `reference`).
struct EngineContext {
  Executor& executor;
  EngineIdentity identity;
  opencl::Runtime* opencl = nullptr;
  // Probe-independent LUTs, baked once per context (shared by the copies of a context).
  std::shared_ptr<LutMemo> luts = std::make_shared<LutMemo>();
};

// The identity of a bake on `runtime` (nullptr: CPU only): its device, driver, build options and
// the digest of the embedded kernel sources.
EngineIdentity IdentityFor(const opencl::Runtime* runtime);

// Resolves `job` against the probe and bakes it. Throws EngineError.
BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control);

// The canonical field-by-field encoding of everything that decides the output, and its SHA-256
// (README, "Cache key"). `job` is the job as requested, before Resolve(): Bake() keys that, so a
// cache finds a result from the input bytes' digest without decoding the probe. An empty
// `identity.kernel_digest` means no OpenCL device (profile defaults resolve to `reference`).
std::string CanonicalKeyText(const Job& job, const std::string& probe_digest,
                             const EngineIdentity& identity);

// Writes every output file and manifest.json into `dir` (which must exist) and returns the
// manifest. Throws EngineError(kIo).
nlohmann::json WriteBakeOutputs(const BakeResult& result, const std::string& dir);

}  // namespace probebake::engine
