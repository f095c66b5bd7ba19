#include "engine/result/bake_result.h"

#include "engine/opencl/runtime.h"

namespace probebake::engine {

EngineIdentity IdentityFor(const opencl::Runtime* runtime) {
  EngineIdentity id;
  if (!runtime) return id;
  id.kernel_digest = std::string(runtime->kernel_digest());
  id.build_options = runtime->build_options();
  id.device = runtime->device_name();
  id.driver = runtime->driver_version();
  return id;
}

}  // namespace probebake::engine
