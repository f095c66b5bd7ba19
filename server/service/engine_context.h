// The one place that builds an engine::EngineContext: `probebaked bake` and every bake slot of the
// daemon get theirs here, so a field added to EngineContext (a device, a program cache) is wired
// in once.
#pragma once

#include "engine/base/executor.h"
#include "engine/pipeline/bake.h"

namespace probebake::service {

// `opencl` (may be null: CPU reference only) must outlive the context.
inline engine::EngineContext MakeEngineContext(engine::Executor& executor,
                                               engine::opencl::Runtime* opencl = nullptr) {
  return engine::EngineContext{executor, engine::IdentityFor(opencl), opencl};
}

}  // namespace probebake::service
