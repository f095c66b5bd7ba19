// A batch file (proto BatchSpec, batch.proto; README, "Batches"), read and checked the same way
// by `probebake bake --batch` and `probebaked bake --batch`: the errors name the field
// ("probes[2].name: ...").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "contract/errors.h"
#include "probebake/v1/batch.pb.h"

namespace probebake::contract {

struct BatchProbeEntry {
  std::string name;          // the probe's output folder under the batch's output folder
  std::string file;          // resolved against the batch file's folder
  nlohmann::json placement;  // {"position", "influence_box", "blend_zone"} as given
};

struct LoadedBatch {
  v1::BakeSpec spec;      // inline, or read from spec_file
  std::string spec_json;  // the spec in JSON form (proto field names)
  std::vector<BatchProbeEntry> probes;
};

// 1 to kMaxBatchProbes probes a batch.
inline constexpr int kMaxBatchProbes = 10000;

// True for a probe name of 1..128 characters of [A-Za-z0-9._-], not starting with '.', and not
// "batch.json" (the report's name).
bool ValidBatchProbeName(const std::string& name);

// Reads and checks the batch file at `path`. Throws BadInputError naming the field (the caller
// names the file).
LoadedBatch LoadBatchFile(const std::string& path);

}  // namespace probebake::contract
