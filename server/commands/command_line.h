// The command line of the in-process subcommands of `probebaked` (bake with --batch, preview,
// cache, validate, plan): each one's options, bound to its options struct, and what runs it.
#pragma once

#include "commands/subcommand.h"

namespace probebake::commands {

Subcommand AddBakeCommand(CLI::App& app);      // `bake PROBE --spec S --out D`, or `--batch B`
Subcommand AddPreviewCommand(CLI::App& app);   // `preview`
Subcommand AddCacheCommand(CLI::App& app);     // `cache stats|ls|verify|gc`
Subcommand AddValidateCommand(CLI::App& app);  // `validate`
Subcommand AddPlanCommand(CLI::App& app);      // `plan`

}  // namespace probebake::commands
