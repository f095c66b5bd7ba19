// Loud OpenCL failures: every error names the OpenCL call, the status code by name (and number),
// and when known the kernel, the program build options and the build log. A ClError is an
// EngineError(kDevice), so the service maps it like every other device failure.
#pragma once

#include <string>
#include <string_view>

#include "engine/base/errors.h"
#include "engine/opencl/cl_api.h"

namespace probebake::engine::opencl {

// "CL_OUT_OF_RESOURCES" for -5, ...; "CL_UNKNOWN_ERROR" for codes OpenCL 1.2 does not define.
std::string_view ClCodeName(cl_int code);

struct ClErrorContext {
  std::string kernel;         // kernel (file stem) involved, if any
  std::string build_options;  // program build options, if a build was involved
  std::string build_log;      // the compiler's log, for build failures
};

class ClError : public EngineError {
 public:
  ClError(cl_int code, std::string call, ClErrorContext context = {});
  cl_int cl_code() const { return cl_code_; }
  std::string_view code_name() const { return ClCodeName(cl_code_); }
  const std::string& call() const { return call_; }
  const ClErrorContext& context() const { return context_; }

 private:
  cl_int cl_code_;
  std::string call_;
  ClErrorContext context_;
};

// Throws ClError unless code == CL_SUCCESS.
inline void Check(cl_int code, const char* call, std::string_view kernel = {}) {
  if (code != CL_SUCCESS) throw ClError(code, call, ClErrorContext{std::string(kernel), {}, {}});
}

}  // namespace probebake::engine::opencl
