// Baking a scene job (README, "The scene"): the plan (plan.h) expanded into one ordinary job per
// lobe family, each baked by Bake(), the results merged in plan order, the LUTs of the models in
// use baked, and the manifest's `scene` section and LUT files written. Bake() and
// WriteBakeOutputs() call these for a job whose `scene` is set.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/lut/lut.h"
#include "engine/planner/plan.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// What a scene bake adds to its BakeResult.
struct SceneBakeExtras {
  ScenePlan plan;
  std::vector<Profile> level_profiles;  // resolved profile of each specular level
  std::optional<DfgLut> dfg;
  std::optional<AmbientBrdfTable> ambient;
};

// `job.scene` must be set. Throws EngineError.
BakeResult BakeScene(const Probe& probe, Job job, EngineContext& context, JobControl& control);

// The number of stages a bake of `job` reports (started.stage_count, the `stage_count` of its
// progress, `validate`'s "stages") for a probe baked at face size `face_size`: StageCount of
// the job as Resolve() completes it, and for a scene the stages of the jobs its plan expands to
// plus one per LUT. Throws EngineError as Resolve() and PlanScene() do.
int BakeStageCount(const Job& job, int face_size, bool opencl);

// Writes the LUT files (EXR and C header) and fills the manifest's `scene` and `luts`, and the
// per-level `family` / `profile` of `specular.levels`.
void WriteSceneOutputs(const BakeResult& result, OutputFiles& out, nlohmann::json& manifest);

}  // namespace probebake::engine
