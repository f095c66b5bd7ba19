// probebaked: the composition root. Subcommands: `bake` (one bake in-process).
#include <CLI/CLI.hpp>

#include "service/bake_command.h"
#include "service/exit_codes.h"

int main(int argc, char** argv) {
  using namespace probebake;
  CLI::App app{"probebaked: image-based lighting baker"};
  app.require_subcommand(1);

  service::BakeCommandOptions bake;
  CLI::App* bake_cmd = app.add_subcommand("bake", "Bake one probe in-process (no network)");
  bake_cmd->add_option("probe", bake.probe, "Probe file (EXR/HDR), or a folder of six faces")
      ->required();
  bake_cmd->add_option("--spec", bake.spec, "Job spec (JSON)")->required();
  bake_cmd->add_option("--out", bake.out, "Output folder")->required();
  bake_cmd->add_option("--threads", bake.threads, "Worker threads (0 = all cores)");
  bake_cmd->add_option("--max-file-bytes", bake.limits.max_file_bytes, "Largest probe file");
  bake_cmd->add_option("--max-pixels", bake.limits.max_pixels, "Largest probe in pixels");
  bake_cmd->add_flag("--quiet", bake.quiet, "No progress on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : service::kExitUsage;
  }
  if (*bake_cmd) return service::RunBakeCommand(bake);
  return service::kExitUsage;
}
