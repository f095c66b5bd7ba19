// Fuzz target: the job spec's JSON parser and validator, the resolution of a job against a probe
// and its cost estimate (what a daemon runs on every request before anything is queued).
#include <cstddef>
#include <cstdint>
#include <string>

#include "contract/errors.h"
#include "engine/base/errors.h"
#include "engine/pipeline/canonical_key.h"
#include "engine/pipeline/cost.h"
#include "service/spec_convert.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probebake;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const engine::Job job = service::ToEngineJob(service::ParseSpecJson(text));
    engine::ProbeShape shape;
    shape.width = 1024;
    shape.height = 512;
    shape.channels = 3;
    shape.layout = engine::Layout::kLatLong;
    shape.native_face = 256;
    shape.face_size = job.input.face_size.value_or(256);
    for (const bool opencl : {true, false}) {
      const engine::JobCost cost = engine::EstimateJobCost(job, shape, opencl);
      if (cost.peak_bytes < 0 || !(cost.work_seconds >= 0)) __builtin_trap();
      engine::Job resolved = job;
      engine::Resolve(resolved, shape.face_size, opencl);
      engine::CanonicalKeyText(job, "sha256:" + std::string(64, '0'), engine::EngineIdentity{});
    }
  } catch (const engine::EngineError&) {
  } catch (const contract::BadInputError&) {
  }
  return 0;
}
