// The OpenCL device identity of `probebaked bake`, remembered in the cache folder so that a cache
// hit does not start OpenCL. The result key holds the device name, driver version and build
// options (README, "Cache key"); finding them means initialising the ICD loader and PoCL
// (clGetPlatformIDs loads every vendor library and PoCL probes the host CPU through LLVM), about
// 170 ms, several times what reading the outputs of a hit costs.
//
// A record is kept at <cache>/device/<fingerprint>, where the fingerprint is the SHA-256 of
// everything that can change which device is picked or how it names itself, without calling
// OpenCL:
//   - the device selection (RuntimeConfig after the PROBEBAKE_CL_* overrides: platform, device,
//     cache_dir, denorms_are_zero), the engine version and the embedded kernel digest;
//   - every environment variable the ICD loader or PoCL reads: OCL_ICD_*, OPENCL_*, POCL_*,
//     CUDA_VISIBLE_DEVICES, ROCR_VISIBLE_DEVICES, LD_LIBRARY_PATH, LD_PRELOAD;
//   - the ICD registry: the name and content of every *.icd in $OCL_ICD_VENDORS (a folder or
//     one file) or /etc/OpenCL/vendors, and for the library each one names, its resolved path,
//     size and modification time (a PoCL upgrade changes the library, hence the record);
//   - the ICD loader the process links (its path from dladdr, size and modification time);
//   - the host CPU as /proc/cpuinfo describes its first processor (vendor, family, model,
//     stepping, model name, flags): PoCL's device name is derived from it, so a cache folder on
//     a disk shared by different machines gets one record per CPU;
//   - the size and modification time of the dpkg status file, which changes with every package
//     installed, removed or upgraded (LLVM, which PoCL uses to name the CPU, included).
// Anything outside that list (a driver replaced in place with the same size and time) is not
// seen; a miss still opens the device and re-records the identity it reports, and the key a miss
// stores under is always computed from the live device, so a stale record can at worst serve a
// hit that the old identity would have served. `probebaked bake --no-device-cache` skips it.
#pragma once

#include <optional>
#include <string>

#include "engine/opencl/runtime.h"
#include "engine/pipeline/bake.h"

namespace probebake::cache {

// The fingerprint of the environment `config` selects a device in (hex SHA-256).
std::string DeviceFingerprint(const engine::opencl::RuntimeConfig& config);

// The identity recorded under `fingerprint` in `cache_dir`, or nullopt (none, or damaged).
std::optional<engine::EngineIdentity> RecordedIdentity(const std::string& cache_dir,
                                                       const std::string& fingerprint);

// Records `identity` (of a Runtime that was opened) under `fingerprint`. Best effort: an
// unwritable folder only costs the next hit the device start-up.
void RecordIdentity(const std::string& cache_dir, const std::string& fingerprint,
                    const engine::EngineIdentity& identity);

}  // namespace probebake::cache
