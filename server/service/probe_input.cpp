#include "service/probe_input.h"

#include <array>
#include <vector>

#include "engine/errors.h"

namespace probebake::service {

using engine::EngineError;
using engine::ErrorCode;
using engine::Layout;

engine::Probe LoadJobProbe(engine::Job& job, std::span<const std::span<const std::byte>> files,
                           const engine::LoadLimits& limits, const std::string& name) {
  if (files.size() == 6) {
    if (job.input.layout != Layout::kAuto && job.input.layout != Layout::kFaces) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "input.layout: \"" + std::string(engine::LayoutName(job.input.layout)) +
                            "\" needs one file, but " + name + " is six face files");
    }
    job.input.layout = Layout::kFaces;
    std::array<std::vector<std::byte>, 6> faces;
    for (int f = 0; f < 6; ++f) faces[f].assign(files[f].begin(), files[f].end());
    return engine::LoadProbeFaces(faces, job.input, limits, name);
  }
  if (files.size() != 1) {
    throw EngineError(
        ErrorCode::kInvalidSpec,
        name + ": a probe is one file or six face files, not " + std::to_string(files.size()));
  }
  if (job.input.layout == Layout::kFaces) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "input.layout: \"faces\" needs six face files, but " + name + " is one file");
  }
  return engine::LoadProbe(files[0], job.input, limits, name);
}

ValidationSummary ValidateJob(engine::Job job, std::span<const std::span<const std::byte>> files,
                              const engine::LoadLimits& limits, const std::string& name) {
  const engine::Probe probe = LoadJobProbe(job, files, limits, name);
  engine::Resolve(job, probe.cube.size);
  ValidationSummary s;
  s.job = std::move(job);
  s.layout = probe.layout;
  s.width = probe.width;
  s.height = probe.height;
  s.face_size = probe.cube.size;
  s.sanitized = probe.sanitized;
  s.probe_digest = probe.digest;
  return s;
}

}  // namespace probebake::service
