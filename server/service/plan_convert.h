// The spec's `scene` section (proto SceneSpec) -> engine::SceneJob, validated field by field
// (errors start with the field path, e.g. "scene.materials[1].roughness[0]: 1.5 is outside [0, 1]").
#pragma once

#include "engine/job/job.h"
#include "probebake/v1/spec.pb.h"

namespace probebake::service {

engine::SceneJob ToSceneJob(const v1::SceneSpec& scene);

}  // namespace probebake::service
