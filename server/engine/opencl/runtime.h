// The OpenCL runtime of one process: device selection, one context, and the programs built from
// the embedded kernels/*.cl (kernel_sources.h), each built once and kept for the process.
//
// Device: by default the first CPU device (PoCL's), else the first device of any type; a config
// (or the environment, see WithEnvironment) picks another by name substring or index. PoCL keeps
// compiled programs in its kernel cache; RuntimeConfig::cache_dir is exported as POCL_CACHE_DIR
// before the first OpenCL call of the process, so a second start of the daemon or of the one-shot
// command loads binaries instead of compiling (README, "OpenCL": cold vs warm start). PoCL reads
// the variable once per process: the first Runtime of a process decides the cache directory.
//
// Build options never include -cl-fast-relaxed-math or -cl-finite-math-only (NaN handling and the
// compensated sums of the kernels depend on IEEE semantics). -cl-denorms-are-zero is on by
// default: the kernels' results were checked to be unchanged by it (opencl_runtime_test).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "engine/opencl/cl_api.h"
#include "engine/opencl/cl_error.h"
#include "engine/opencl/handles.h"

namespace probebake::engine::opencl {

// What decides which device runs the kernels and how they are built (part of the cache key).
struct RuntimeConfig {
  std::string platform;   // substring of the platform name (case-insensitive), or a 0-based index
  std::string device;     // substring of the device name (case-insensitive), or a 0-based index
  std::string cache_dir;  // PoCL kernel cache directory; "" keeps POCL_CACHE_DIR / PoCL's default
  bool denorms_are_zero = true;
};

// `config` with PROBEBAKE_CL_PLATFORM, PROBEBAKE_CL_DEVICE and PROBEBAKE_CL_CACHE_DIR applied
// over it where they are set and non-empty (the composition root calls this; the runtime itself
// never reads the environment).
RuntimeConfig WithEnvironment(RuntimeConfig config);

struct BuildRecord {
  std::string kernel;
  double build_ms = 0.0;  // clCreateProgramWithSource + clBuildProgram wall time
};

class Runtime {
 public:
  // Selects the device and creates the context. Throws ClError (kDevice) naming what was found
  // when nothing matches.
  explicit Runtime(const RuntimeConfig& config);
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  const std::string& platform_name() const { return platform_name_; }
  const std::string& device_name() const { return device_name_; }
  const std::string& driver_version() const { return driver_version_; }
  const std::string& build_options() const { return build_options_; }
  const std::string& cache_dir() const {
    return cache_dir_;
  }                                        // effective POCL_CACHE_DIR ("" = default)
  std::string_view kernel_digest() const;  // EmbeddedKernelSetDigest()
  double init_ms() const { return init_ms_; }
  cl_context context() const { return context_.get(); }
  cl_device_id device() const { return device_; }

  // The program of kernels/<name>.cl, built with build_options() on first use, then kept.
  // Thread-safe. Throws ClError with the build log on failure.
  cl_program ProgramFor(std::string_view name);
  // A new kernel object for kernel <name> of program <name> (one per caller: kernels hold args).
  Kernel NewKernel(std::string_view name);
  // An in-order command queue on the device.
  Queue NewQueue();
  // A device buffer; with host data the bytes are copied in, unless flags has CL_MEM_USE_HOST_PTR
  // (the buffer then lives in the host block, which must outlive it).
  Buffer NewBuffer(cl_mem_flags flags, std::size_t bytes, const void* host = nullptr);

  // Builds every embedded kernel now, returning the time ProgramFor took for each (a program that
  // another thread is building counts the wait; one already built, ~0).
  std::vector<BuildRecord> BuildAll();
  // Every build done so far, in order.
  std::vector<BuildRecord> build_records() const;

  // Builds `source` as a program named `name` with the runtime's options, not cached (tests).
  Program BuildSource(std::string_view name, std::string_view source);

 private:
  Program Build(std::string_view name, const std::string& source);

  std::string platform_name_, device_name_, driver_version_, build_options_, cache_dir_;
  cl_platform_id platform_ = nullptr;
  cl_device_id device_ = nullptr;
  Context context_;
  double init_ms_ = 0.0;
  // One slot per program, built once under its own lock, so programs build side by side (a
  // daemon's background build and a job's own need) and a built one never waits.
  struct ProgramSlot {
    std::mutex mutex;
    Program program;
  };
  mutable std::mutex mutex_;  // guards programs_ (the map, not the slots) and records_
  std::map<std::string, std::shared_ptr<ProgramSlot>, std::less<>> programs_;
  std::vector<BuildRecord> records_;
};

// The text of embedded kernel file `file` with every `#include "x.clh"` line replaced by the
// embedded x.clh (each header once), so programs build from memory without include paths.
// Throws EngineError(kInternal) for a missing file.
std::string ResolveKernelSource(std::string_view file);

}  // namespace probebake::engine::opencl
