// `probebake preview`: a bake with a preview section (client/cli/preview.cpp).
#pragma once

#include "cli/commands.h"

namespace probebake::cli {

// options.spec may be empty (the default preview spec). Returns the exit code of the bake.
int RunPreview(const CommonOptions& common, const BakeOptions& options,
               InterruptWatcher& interrupt);

}  // namespace probebake::cli
