// `probebake validate`: runs `probebaked validate` (the probebaked next to this program), whose
// checks are the ones every bake runs, so the CLI itself links no engine.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cli/commands.h"
#include "cli/connection.h"
#include "cli/exit_codes.h"

namespace probebake::cli {

int RunValidate(const CommonOptions& common, const std::string& probe, const std::string& spec) {
  std::string binary;
  try {
    binary = FindDaemonBinary();
  } catch (const ConnectError& e) {
    std::fprintf(stderr, "probebake: error: %s\n", e.what());
    return kExitInternal;
  }
  std::vector<std::string> args = {binary, "validate", "--spec", spec};
  if (!probe.empty()) args.push_back(probe);
  if (common.json) args.push_back("--json");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(stdout);
  // The signals the watcher thread took are blocked in this thread: unblock them, so Ctrl-C
  // stops the validation.
  sigset_t none;
  sigemptyset(&none);
  ::pthread_sigmask(SIG_SETMASK, &none, nullptr);
  ::execv(binary.c_str(), argv.data());
  std::fprintf(stderr, "probebake: error: cannot run %s: %s\n", binary.c_str(),
               std::strerror(errno));
  return kExitInternal;
}

}  // namespace probebake::cli
