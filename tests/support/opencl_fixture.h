// The OpenCL runtime and worker pool shared by the OpenCL unit tests: one of each per test
// process, with PoCL's kernel cache in the build folder so programs compile once per build.
#pragma once

#include "engine/base/executor.h"
#include "engine/opencl/runtime.h"

namespace probebake::test_support {

engine::opencl::Runtime& TestRuntime();
engine::Executor& TestExecutor();

}  // namespace probebake::test_support
