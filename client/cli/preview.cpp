// `probebake preview PROBE [--spec SPEC.json] --out DIR [--server ADDR] [--json]`: a bake whose
// spec has a preview section (docs/runtime.md, "Preview"). The preview is one more output of the
// Bake RPC, not an RPC of its own: it is rendered from the bake's own outputs inside the same
// job, so it shares the bake's cache key, progress events, cancellation, deadline and atomic
// output folder, and the manifest links it like every other output (a separate Preview RPC
// would have to re-send or re-bake the outputs it lights the spheres with). So this command
// only adds "preview": {} to the spec (or, without --spec, uses contract::kDefaultPreviewSpec,
// the same default as `probebaked preview`) and bakes it as `probebake bake` does.
#include "cli/preview.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/failure.h"
#include "contract/exit_codes.h"
#include "contract/preview_spec.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::cli {

int RunPreview(const CommonOptions& common, const BakeOptions& options,
               InterruptWatcher& interrupt) {
  v1::BakeSpec spec;
  try {
    spec = contract::PreviewSpec(options.spec);
  } catch (const contract::BadInputError& e) {
    return ReportFailure(contract::kExitBadInput, "INVALID_ARGUMENT", e.what());
  }
  const BakeOutcome outcome = BakeWithSpec(common, options, spec, interrupt);
  if (outcome.exit_code == contract::kExitOk && !common.json) {
    std::printf("%s/manifest.json\n",
                std::filesystem::absolute(options.out).lexically_normal().string().c_str());
  }
  return outcome.exit_code;
}

}  // namespace probebake::cli
