// Running one kernel from host code: its arguments set in order by one call, its launches and the
// blocking reads of its results, each naming the kernel on failure (ClError). Code outside this
// folder runs device code only through these, never through the OpenCL API itself.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <string>
#include <string_view>

#include "engine/opencl/cl_error.h"
#include "engine/opencl/handles.h"
#include "engine/opencl/runtime.h"

namespace probebake::engine::opencl {

class KernelLaunch {
 public:
  // Kernel `name` of the embedded program of the same name (Runtime::NewKernel).
  KernelLaunch(Runtime& runtime, std::string_view name)
      : kernel_(runtime.NewKernel(name)), name_(name) {}
  // Kernel `name` of a program built elsewhere (Runtime::BuildSource).
  KernelLaunch(cl_program program, std::string_view name);

  // Sets arguments 0 .. sizeof...(args) - 1 in the kernel's parameter order: a Buffer passes its
  // cl_mem, anything else its bytes (cl_int, cl_float, cl_float4, ...).
  template <typename... A>
  KernelLaunch& Args(const A&... args) {
    cl_uint index = 0;
    (Set(index++, args), ...);
    return *this;
  }

  // Enqueues the kernel over `global` work-items (1 to 3 dimensions), from `offset` if given, in
  // work-groups of `local` if given (else the driver's choice).
  void Enqueue(const Queue& queue, std::initializer_list<std::size_t> global,
               std::initializer_list<std::size_t> offset = {},
               std::initializer_list<std::size_t> local = {}) const;

 private:
  template <typename T>
  void Set(cl_uint index, const T& value) {
    Check(clSetKernelArg(kernel_.get(), index, sizeof(T), &value), "clSetKernelArg", name_);
  }
  void Set(cl_uint index, const Buffer& buffer) {
    const cl_mem mem = buffer.get();
    Set(index, mem);
  }

  Kernel kernel_;
  std::string name_;
};

// Copies `bytes` of `buffer` into `host` once the queue's work before it is done.
void ReadBuffer(const Queue& queue, const Buffer& buffer, void* host, std::size_t bytes,
                std::string_view name);
// Waits for every command of `queue`.
void Finish(const Queue& queue, std::string_view name);

}  // namespace probebake::engine::opencl
