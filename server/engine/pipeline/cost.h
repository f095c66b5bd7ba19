// Admission by cost (README, "Limits"): what a bake will take, estimated from the job and the
// probe's headers before any pixel is decoded, and the check every bake runs against the limits
// of the daemon or the command before it is queued or started.
//
// Memory. The estimate is an upper bound of the resident bytes a bake adds to its process, as the
// sum of what is alive at its peak (the encode, when every output cube and its encoded bytes
// coexist with the source), with per-texel costs measured on this project's machine
// (tests/integration/cost_test.cpp bakes a set of jobs and checks measured <= estimate):
//   decode       width x height x (4 x channels + 12) bytes while the image is read;
//   source cube  6 P^2 x 12 bytes at the bake's face size P (RGB float);
//   reference    6 P^2 x 56 bytes for the float64 source texels (direction, solid angle, RGB);
//   device       6 P^2 x kDeviceBytesPerTexel for the OpenCL copy of the source and its moment
//                pyramid (every node's geometry, moments and bounds);
//   outputs      6 S^2 x kOutputBytesPerTexel per output cube of face size S (the float cube, its
//                EXR staging and encoded bytes), and again for each container that repacks them;
//   gathers      6 S^2 x a per-lobe cost for the plan's node lists and the tiles' raw sums (wide
//                lobes - irradiance - keep more nodes per tile than narrow ones).
// Time. Work seconds are seconds on the reference machine (2 cores): texel pairs over the measured
// pair rates of the float64 reference and the OpenCL brute force, a per-output-texel cost for the
// gathers, and per-texel costs of the lat-long resampling, SH projection and EXR encoding. They
// are an estimate to refuse what would hold a bake slot for long, not a promise; the daemon's
// per-job time limit (max_job_seconds) bounds the wall clock.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/image/probe.h"
#include "engine/job/job.h"

namespace probebake::engine {

// Resident bytes of a process that has opened the engine (OpenCL runtime and compiled programs
// included); not part of a job's estimate.
inline constexpr std::int64_t kEngineBaseBytes = std::int64_t{256} << 20;

struct CostItem {
  std::string field;  // the spec field the cost comes from ("input.face_size", "irradiance.size")
  std::int64_t bytes = 0;
  double seconds = 0.0;
};

struct JobCost {
  int face_size = 0;            // the source face size the job bakes at
  std::int64_t peak_bytes = 0;  // resident bytes the bake adds at its peak (upper bound)
  double work_seconds = 0.0;    // estimated seconds on the reference machine
  std::vector<CostItem> items;  // what each part contributes
};

struct CostLimits {
  std::int64_t max_job_bytes = std::int64_t{4} << 30;  // 0 = no limit
  double max_job_work_seconds = 300.0;                 // 0 = no limit
};

// Estimates a bake of `job` (as requested, before Resolve) over a probe of `shape` on an engine
// with (`opencl`) or without an OpenCL device. Throws EngineError for a job Resolve refuses.
JobCost EstimateJobCost(const Job& job, const ProbeShape& shape, bool opencl);

// Throws EngineError(kLimitExceeded) when `cost` is over `limits`, naming the limit, the estimate
// and the field that contributes most to it.
void CheckJobCost(const JobCost& cost, const CostLimits& limits);

// The cost as JSON: {"face_size", "peak_bytes", "work_seconds", "items": [{field, bytes,
// seconds}]} (`probebaked validate --cost`, the daemon's refusal log line).
std::string JobCostText(const JobCost& cost);

}  // namespace probebake::engine
