// `probebaked bake --batch B.json --out DIR [--json]`: every probe of a batch (proto
// BatchSpec, batch.proto) baked in this process, one after another, each with its own cache
// lookup; DIR/<name>/ per probe (published atomically) and DIR/batch.json with per-probe status,
// key, cache hit, error and the placement data (README, "Batches").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands/bake_command.h"

namespace probebake::commands {

struct BatchCommandOptions {
  std::string batch;
  bool json = false;        // JSON-lines events on stdout
  BakeCommandOptions bake;  // out = DIR; probe and spec are taken from the batch
};

int RunBatchCommand(const BatchCommandOptions& options);

}  // namespace probebake::commands
