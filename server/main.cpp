// probebaked: the composition root. Each subcommand (in-process bakes and checks in commands/, the
// daemon in daemon/) defines its own options and runs from here; everything the daemon runs on is
// created in daemon/serve.cpp and passed in.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands/command_line.h"
#include "contract/command_docs.h"
#include "daemon/health.h"
#include "daemon/serve.h"
#include "engine/base/errors.h"
#include "engine/opencl/kernel_sources.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/canonical_key.h"
#include "engine/result/bake_result.h"
#include "service/exit_codes.h"

#ifndef PROBEBAKE_VERSION
#define PROBEBAKE_VERSION "0.0.0"
#endif

namespace {

// `probebaked --version`: what goes into every cache key besides the job (engine version, key
// encoding, kernel digest; pipeline/canonical_key.h) and the OpenCL device a bake would open
// (PROBEBAKE_CL_* pick another, as for every bake), or why there is none.
std::string VersionText() {
  using namespace probebake::engine;
  std::string text = std::string("probebaked ") + PROBEBAKE_VERSION + "\n";
  text += std::string("engine         ") + kEngineVersion + " (cache key " +
          std::string(kCanonicalKeyFormat) + ")\n";
  text += "kernel digest  " + std::string(EmbeddedKernelSetDigest()) + "\n";
  try {
    const opencl::Runtime runtime(opencl::WithEnvironment({}));
    text += "device         " + runtime.device_name() + " (" + runtime.platform_name() + ", " +
            runtime.driver_version() + ")";
  } catch (const EngineError& e) {
    text += std::string("device         cpu: the float64 reference (no OpenCL device: ") +
            e.what() + ")";
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace probebake;
  CLI::App app{"image-based lighting baker: in-process bakes and checks, and the daemon",
               "probebaked"};
  app.footer(contract::ExitCodeHelp());
  app.set_version_flag("--version", VersionText,
                       "Version, engine version and cache-key encoding, kernel digest, and the "
                       "OpenCL device a bake would use");
  app.require_subcommand(1);
  const std::vector<commands::Subcommand> subcommands = {
      commands::AddBakeCommand(app),  commands::AddPreviewCommand(app),
      commands::AddCacheCommand(app), commands::AddValidateCommand(app),
      commands::AddPlanCommand(app),  daemon::AddServeCommand(app, PROBEBAKE_VERSION),
      daemon::AddHealthCommand(app)};
  const contract::DocCommands docs(app, PROBEBAKE_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : service::kExitUsage;
  }
  try {
    if (docs.Run()) return service::kExitOk;
    for (const commands::Subcommand& s : subcommands)
      if (*s.command) return s.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebaked: internal error: %s\n", e.what());
    return service::kExitInternal;
  }
  return service::kExitUsage;
}
