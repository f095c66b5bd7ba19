// Reading a probe named on a command line (contract/face_files.h: one image file, or a folder of
// six face files). Each file's SHA-256 is computed here, once; the cached bake keys and loads
// with it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"

namespace probebake::commands {

// The files of the probe at `path` with their digests, `input.layout` resolved for them
// (engine::ResolveProbeLayout: a folder is "faces"). Throws EngineError (kUnreadableInput,
// kLimitExceeded, kInvalidSpec).
std::vector<engine::ProbeFile> ReadProbeFiles(const std::string& path, engine::InputOptions& input,
                                              const engine::LoadLimits& limits);

// The whole text of a file the command reads (a spec, a batch). `what` names it in the message.
// Throws EngineError(kUnreadableInput).
std::string ReadInputText(const std::string& path, const char* what);

// What loading a probe and resolving a job against it gives, without baking.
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
// first kernel dispatch (`probebaked validate`, which `probebake validate` runs, and `plan`).
ValidationSummary ValidateJob(engine::Job job, std::span<const engine::ProbeFile> files,
                              const engine::LoadLimits& limits, const std::string& name);

}  // namespace probebake::commands
