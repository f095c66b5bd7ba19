// The stages of one bake that has no scene: irradiance, SH, each specular level and the preview,
// each on the profile the resolved job names. A scene bake (plan_bake.h) runs these once per
// planned job; Bake() (bake.h) dispatches to one or the other.
#pragma once

#include "engine/base/executor.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// Resolves `job` (which has no scene) against the probe and runs its stages. Throws EngineError.
BakeResult BakeStages(const Probe& probe, Job job, EngineContext& context, JobControl& control);

}  // namespace probebake::engine
