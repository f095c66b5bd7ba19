// `probebake validate`: runs `probebaked validate` (the probebaked next to this program), whose
// checks are the ones every bake runs, so the CLI itself links no engine.
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/connection.h"

namespace probebake::cli {

int RunValidate(const CommonOptions& common, const std::string& probe, const std::string& spec) {
  std::vector<std::string> args = {"validate", "--spec", spec};
  if (!probe.empty()) args.push_back(probe);
  if (common.json) args.push_back("--json");
  return ExecDaemon(args);
}

}  // namespace probebake::cli
