// `probebaked bake --batch B.json --out DIR [--json]`: every probe of a batch (proto
// BatchSpec, batch.proto) baked in this process, one after another, each with its own cache
// lookup; DIR/<name>/ per probe (published atomically) and DIR/batch.json with per-probe status,
// key, cache hit, error and the placement data (README, "Batches").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "probebake/v1/batch.pb.h"
#include "service/bake_command.h"

namespace probebake::service {

// Exit code of a batch in which some probes failed and at least one succeeded (README, "Exit
// codes"). All succeeded: 0; all failed: the code of the first failure.
inline constexpr int kExitPartialBatch = 8;

struct BatchProbeEntry {
  std::string name;
  std::string file;      // resolved against the batch file's folder
  nlohmann::json placement;  // {"position", "influence_box", "blend_zone"} as given
};

struct LoadedBatch {
  v1::BakeSpec spec;
  std::string spec_json;  // the spec in JSON form (proto field names)
  std::vector<BatchProbeEntry> probes;
};

// Reads and validates a batch file (errors name the field: "probes[2].name: ..."). Throws
// EngineError(kInvalidSpec) / (kIo).
LoadedBatch LoadBatchFile(const std::string& path);

struct BatchCommandOptions {
  std::string batch;
  bool json = false;  // JSON-lines events on stdout
  BakeCommandOptions bake;  // out = DIR; probe and spec are taken from the batch
};

int RunBatchCommand(const BatchCommandOptions& options);

}  // namespace probebake::service
