#include "engine/opencl/launch.h"

#include <vector>

#include "engine/base/errors.h"

namespace probebake::engine::opencl {

KernelLaunch::KernelLaunch(cl_program program, std::string_view name) : name_(name) {
  cl_int err = CL_SUCCESS;
  kernel_ = Kernel(clCreateKernel(program, name_.c_str(), &err));
  Check(err, "clCreateKernel", name_);
}

void KernelLaunch::Enqueue(const Queue& queue, std::initializer_list<std::size_t> global,
                           std::initializer_list<std::size_t> offset,
                           std::initializer_list<std::size_t> local) const {
  const auto dims = static_cast<cl_uint>(global.size());
  if (dims < 1 || dims > 3 || (offset.size() != 0 && offset.size() != dims) ||
      (local.size() != 0 && local.size() != dims)) {
    throw EngineError(ErrorCode::kInternal, name_ + ": launch dimensions do not match");
  }
  Check(clEnqueueNDRangeKernel(queue.get(), kernel_.get(), dims,
                               offset.size() ? offset.begin() : nullptr, global.begin(),
                               local.size() ? local.begin() : nullptr, 0, nullptr, nullptr),
        "clEnqueueNDRangeKernel", name_);
}

void ReadBuffer(const Queue& queue, const Buffer& buffer, void* host, std::size_t bytes,
                std::string_view name) {
  Check(
      clEnqueueReadBuffer(queue.get(), buffer.get(), CL_TRUE, 0, bytes, host, 0, nullptr, nullptr),
      "clEnqueueReadBuffer", name);
}

void Finish(const Queue& queue, std::string_view name) {
  Check(clFinish(queue.get()), "clFinish", name);
}

}  // namespace probebake::engine::opencl
