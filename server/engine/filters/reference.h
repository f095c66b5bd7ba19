// The `reference` profile: float64 brute force, the oracle every fast path is judged by.
//
// Definition (CONVENTIONS.md): for an output direction r,
//     out(r) = sum_j L_j w_j(r) / sum_j w_j(r),   w_j(r) = Omega_j * K(r, omega_j)
// over every texel j of the source cube, omega_j the direction through its centre and Omega_j its
// exact solid angle; accumulated in double. Kernels K, with c = r . omega_j:
//     irradiance  K = max(0, c)                           (the 1/pi cancels in the ratio)
//     phong(p)    K = max(0, c)^p                         ((p+1)/2pi cancels)
//     ggx(alpha)  K = D(h) max(0, c),  h = normalize(r + omega_j),
//                 D = alpha^2 / (pi ((r.h)^2 (alpha^2 - 1) + 1)^2)
// Accuracy rearrangements (each exact in real arithmetic):
//   1 - c = |r - omega|^2 / 2 for unit vectors, free of the cancellation in 1 - dot;
//   max(0,c)^p = exp(p log1p(-(1 - c)));
//   (r.h)^2 = (1 + c)/2, so (r.h)^2 (alpha^2 - 1) + 1 = (1 - c)/2 + alpha^2 (1 + c)/2.
// If every weight underflows to 0 (a lobe far narrower than a texel), the output is the nearest
// source texel (largest c), never 0/0.
//
// SH: L_lm = sum_j L_j Y_lm(omega_j) Omega_j (no renormalisation: sum Omega = 4pi to 1e-15).
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/job/job.h"
#include "engine/math/sh.h"

namespace probebake::engine {

// A cube's texels as float64 structure-of-arrays, built once per source and shared by filters.
struct SourceTexels {
  std::vector<double> x, y, z;  // unit directions of texel centres
  std::vector<double> omega;    // exact solid angles
  std::vector<double> r, g, b;  // radiance
  std::size_t size() const { return x.size(); }
};
SourceTexels MakeSourceTexels(const CubeMap& cube);

enum class ReferenceKernel { kCosine, kPhong, kGgx };

struct ReferenceLobe {
  ReferenceKernel kernel = ReferenceKernel::kCosine;
  double exponent = 0.0;  // phong
  double alpha = 0.0;     // ggx
};

// One output direction (unit r). Returns RGB.
std::array<double, 3> ReferenceFilterAt(const SourceTexels& src, const ReferenceLobe& lobe,
                                        const glm::dvec3& r);

// Every texel of an output cube of face size `size`. Calls control.Check() and Progress() from
// the calling thread between batches of output texels.
CubeMap ReferenceFilterCube(const SourceTexels& src, const ReferenceLobe& lobe, int size,
                            Executor& executor, JobControl& control, std::string_view stage_name,
                            int stage, int stages);

// SH projection of every source texel (deterministic: fixed chunking, chunk sums added in order).
ShCoefficients ReferenceShProject(const SourceTexels& src, int order, Executor& executor);

// The level kernel as a reference lobe (mirror levels have none: they are the source itself).
ReferenceLobe LobeForLevel(const LevelKernel& kernel);

}  // namespace probebake::engine
