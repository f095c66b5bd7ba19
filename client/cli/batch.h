// `probebake bake --batch B.json --out DIR [--json]` (README, "Batches") and `probebake plan`.
#pragma once

#include <string>

#include "cli/commands.h"
#include "cli/interrupt.h"

namespace probebake::cli {

// Each probe of the batch is its own Bake RPC (so each hits the cache alone), `jobs` at a time;
// DIR/<name>/ per probe, DIR/batch.json with per-probe status, key, cache hit, error and placement.
// `each` gives every probe's bake its options (out = DIR, timeout, no_cache); probe and spec come
// from the batch. Exit code: 0 if every probe succeeded, kExitPartialBatch if some did, else the
// first failure's.
int RunBatch(const CommonOptions& common, const std::string& batch, const BakeOptions& each,
             int jobs, InterruptWatcher& interrupt);

// Runs `probebaked plan SPEC [--probe P] [--json]` (replaces this process).
int RunPlan(const CommonOptions& common, const std::string& spec, const std::string& probe);

}  // namespace probebake::cli
