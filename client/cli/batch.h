// `probebake bake --batch B.json --out DIR [--json]` (README, "Batches") and `probebake plan`.
#pragma once

#include <string>

#include "cli/commands.h"
#include "cli/interrupt.h"

namespace probebake::cli {

// Exit code of a batch in which some probes failed and at least one succeeded. All succeeded: 0;
// all failed: the exit code of the first failure (README, "Exit codes").
inline constexpr int kExitPartialBatch = 8;

// Each probe of the batch is its own Bake RPC (so each hits the cache alone), one after another;
// DIR/<name>/ per probe, DIR/batch.json with per-probe status, key, cache hit, error and placement.
int RunBatch(const CommonOptions& common, const std::string& batch, const std::string& out,
             double timeout_seconds, InterruptWatcher& interrupt);

// Runs `probebaked plan SPEC [--probe P] [--json]` (replaces this process).
int RunPlan(const CommonOptions& common, const std::string& spec, const std::string& probe);

}  // namespace probebake::cli
