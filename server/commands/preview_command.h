// `probebaked preview PROBE [--spec SPEC.json] --out DIR`: a bake with a preview section, the
// spec contract::PreviewSpec makes (contract/preview_spec.h), then exactly `probebaked bake`,
// cache included.
#pragma once

#include "commands/bake_command.h"

namespace probebake::commands {

int RunPreviewCommand(const BakeCommandOptions& options);

}  // namespace probebake::commands
