// `probebake plan SPEC [--probe P] [--json]`: runs `probebaked plan` (the probebaked next to this
// program), as `probebake validate` runs `probebaked validate`: the planner is engine code, and the
// thin CLI links no engine.
#include <string>
#include <vector>

#include "cli/batch.h"
#include "cli/connection.h"

namespace probebake::cli {

int RunPlan(const CommonOptions& common, const std::string& spec, const std::string& probe) {
  std::vector<std::string> args = {"plan", spec};
  if (!probe.empty()) {
    args.push_back("--probe");
    args.push_back(probe);
  }
  if (common.json) args.push_back("--json");
  return ExecDaemon(args);
}

}  // namespace probebake::cli
