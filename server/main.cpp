// probebaked: the composition root. Each subcommand (in-process bakes and checks in commands/, the
// daemon in daemon/) defines its own options and runs from here; everything the daemon runs on is
// created in daemon/serve.cpp and passed in.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <vector>

#include "commands/command_line.h"
#include "daemon/health.h"
#include "daemon/serve.h"
#include "service/exit_codes.h"

#ifndef PROBEBAKE_VERSION
#define PROBEBAKE_VERSION "0.0.0"
#endif

int main(int argc, char** argv) {
  using namespace probebake;
  CLI::App app{"probebaked: image-based lighting baker"};
  app.require_subcommand(1);
  const std::vector<commands::Subcommand> subcommands = {
      commands::AddBakeCommand(app),  commands::AddPreviewCommand(app),
      commands::AddCacheCommand(app), commands::AddValidateCommand(app),
      commands::AddPlanCommand(app),  daemon::AddServeCommand(app, PROBEBAKE_VERSION),
      daemon::AddHealthCommand(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : service::kExitUsage;
  }
  try {
    for (const commands::Subcommand& s : subcommands)
      if (*s.command) return s.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebaked: internal error: %s\n", e.what());
    return service::kExitInternal;
  }
  return service::kExitUsage;
}
