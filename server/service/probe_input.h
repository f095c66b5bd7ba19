// A job's probe from the bytes of its file(s), loaded the way every bake loads it, and the check of
// a spec against a probe without baking: the daemon runs it on every job, `probebake validate`
// runs the same code locally.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "engine/image.h"
#include "engine/job.h"
#include "engine/probe.h"

namespace probebake::service {

// Loads the probe of `job` from one image file, or from six face files in face order
// (+X, -X, +Y, -Y, +Z, -Z). Six files need layout "auto" or "faces" (it is set to "faces");
// one file may not be "faces". Throws EngineError naming the field or file.
engine::Probe LoadJobProbe(engine::Job& job, std::span<const std::span<const std::byte>> files,
                           const engine::LoadLimits& limits, const std::string& name);

struct ValidationSummary {
  engine::Job job;  // resolved against the probe
  engine::Layout layout = engine::Layout::kAuto;
  int width = 0;
  int height = 0;
  int face_size = 0;
  engine::SanitizeStats sanitized;
  std::string probe_digest;
};

// Loads the probe and resolves the job against it, throwing what a bake would throw before its
// first kernel dispatch.
ValidationSummary ValidateJob(engine::Job job, std::span<const std::span<const std::byte>> files,
                              const engine::LoadLimits& limits, const std::string& name);

}  // namespace probebake::service
