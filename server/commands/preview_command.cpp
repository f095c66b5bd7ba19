#include "commands/preview_command.h"

#include <cstdio>

#include "contract/preview_spec.h"
#include "probebake/v1/spec.pb.h"
#include "service/exit_codes.h"

namespace probebake::commands {

int RunPreviewCommand(const BakeCommandOptions& options) {
  v1::BakeSpec spec;
  try {
    spec = contract::PreviewSpec(options.spec);
  } catch (const contract::BadInputError& e) {
    std::fprintf(stderr, "probebaked: error [invalid_spec]: %s\n", e.what());
    return service::kExitBadInput;
  }
  return RunBakeCommand(options, &spec);
}

}  // namespace probebake::commands
