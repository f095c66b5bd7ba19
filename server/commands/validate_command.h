// `probebaked validate [PROBE] --spec SPEC.json [--json]`: checks a spec, and a probe against it,
// with the validator every bake runs (service/probe_input.h), without baking. `probebake validate`
// runs this command of the probebaked next to it, so the thin CLI needs no engine.
#pragma once

#include <string>

#include "engine/image/image.h"
#include "engine/pipeline/cost.h"

namespace probebake::commands {

struct ValidateCommandOptions {
  std::string probe;  // a file, a folder of six faces, or "" to check the spec alone
  std::string spec;
  bool json = false;  // a JSON report on stdout
  engine::LoadLimits limits;
  // The job's estimated cost is reported (and checked against these) for an engine with an
  // OpenCL device, or without one with no_opencl.
  engine::CostLimits cost_limits;
  bool no_opencl = false;
};

// With a probe, the report holds the job's estimated cost ("cost": engine/pipeline/cost.h
// JobCostText), checked against options.cost_limits as a bake would be.
// Returns the exit code (service/exit_codes.h): 0 valid, 3 invalid (the message names the field
// or file), 6 over a limit.
int RunValidateCommand(const ValidateCommandOptions& options);

}  // namespace probebake::commands
