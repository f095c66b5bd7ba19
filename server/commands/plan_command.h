// `probebaked plan SPEC [--probe P] [--json] [--no-opencl]`: what a scene spec would bake (levels,
// sizes, bytes, predicted errors, estimated time, material -> level mapping) without baking.
// `probebake plan` runs this command of the probebaked next to it, as `probebake validate` does.
#pragma once

#include <string>

#include "engine/base/errors.h"
#include "engine/image/image.h"

namespace probebake::commands {

// The face size assumed without a probe and without input.face_size: that of a 1024 x 512
// lat-long probe (the bundled probes' size).
inline constexpr int kPlanAssumedFaceSize = 256;

struct PlanCommandOptions {
  std::string spec;
  std::string probe;       // "" : the face size is input.face_size or kPlanAssumedFaceSize
  bool json = false;       // the plan as one JSON object on stdout (the manifest's `scene` form)
  bool no_opencl = false;  // estimate times for the CPU reference profiles
  engine::LoadLimits limits;
};

// Returns the exit code: 0, 3 for an invalid spec / probe (the message names the field).
int RunPlanCommand(const PlanCommandOptions& options);

// How `plan` and `validate` end a failure: "<command>: error [KIND]: message" on stderr and, with
// --json, the exit event both command lines end a failed --json output with
// (contract::ExitEventLine) as stdout's last line. Returns the exit code.
int ReportCommandFailure(const char* command, bool json, const engine::EngineError& e);

}  // namespace probebake::commands
