// `probebake plan SPEC [--probe P] [--json]`: runs `probebaked plan` (the probebaked next to this
// program), as `probebake validate` runs `probebaked validate`: the planner is engine code, and the
// thin CLI links no engine.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cli/batch.h"
#include "cli/connection.h"
#include "cli/exit_codes.h"

namespace probebake::cli {

int RunPlan(const CommonOptions& common, const std::string& spec, const std::string& probe) {
  std::string binary;
  try {
    binary = FindDaemonBinary();
  } catch (const ConnectError& e) {
    std::fprintf(stderr, "probebake: error: %s\n", e.what());
    return kExitInternal;
  }
  std::vector<std::string> args = {binary, "plan", spec};
  if (!probe.empty()) {
    args.push_back("--probe");
    args.push_back(probe);
  }
  if (common.json) args.push_back("--json");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  sigset_t none;
  sigemptyset(&none);
  ::pthread_sigmask(SIG_SETMASK, &none, nullptr);
  ::execv(binary.c_str(), argv.data());
  std::fprintf(stderr, "probebake: error: cannot run %s: %s\n", binary.c_str(),
               std::strerror(errno));
  return kExitInternal;
}

}  // namespace probebake::cli
