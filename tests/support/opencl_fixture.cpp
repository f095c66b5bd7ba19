#include "support/opencl_fixture.h"

#include <string>

namespace probebake::test_support {

engine::opencl::Runtime& TestRuntime() {
  static engine::opencl::Runtime runtime([] {
    engine::opencl::RuntimeConfig c;
    c.cache_dir = std::string(PROBEBAKE_BUILD_DIR) + "/pocl-kcache";
    return c;
  }());
  return runtime;
}

engine::Executor& TestExecutor() {
  static engine::Executor executor(2);
  return executor;
}

}  // namespace probebake::test_support
