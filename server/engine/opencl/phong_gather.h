// The `phong` profile on OpenCL (kernels/phong_gather.cl): the spherical Phong kernel
// max(0, r.l)^p gathered across faces over the moment pyramid of the source (gather_plan.h), the
// hierarchical answer to the talk's "9 rectangles per face" (S24): near the lobe every source
// texel is summed, further out whole pyramid nodes with a second-order correction, and beyond the
// angular cutoff nothing.
//
// Angular cutoff (docs/formulas.md 4.2): theta_c = acos(epsilon^(1/p)), where the kernel has fallen
// to epsilon times its peak; the kernel mass beyond it is epsilon^((p+1)/p) ~ epsilon of the total,
// so dropping it moves an output by at most epsilon (max L / out) relative. Cutoffs at or beyond
// pi/2 are no cutoff (the horizon is one already).
//
// Source mip (the finest pyramid level used near the lobe): the plan of the GGX profile with the
// equivalent width alpha_eq = 0.91 / sqrt(p) (GGX and Phong lobes of equal half-width: GGX in r
// falls to half at theta = 1.29 alpha, Phong at 1.18 / sqrt(p)); its node size rule (node width
// <= finest x 2 alpha_eq, about a third of the Phong standard deviation 1 / sqrt(p) at the
// default 0.25) is what keeps the Taylor error of a node below the profile's bound
// (tests/unit/opencl_phong_test.cpp measures it).
//
// Directions: texel centres, or any per-texel directions (the bent / warp fix-ups and the
// bent_phong profile, edge_fixup.h FixupFilterDirections); the same plan machinery then runs on
// caps widened by the largest displacement.
#pragma once

#include <glm/vec3.hpp>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/hierarchy/gather_plan.h"
#include "engine/opencl/filters.h"

namespace probebake::engine::opencl {

// Below this exponent the level is the brute_force sum (filters.h BruteForceCube / BruteForceAt):
// c^p with p < 2 has an unbounded second derivative at the horizon, where the node Taylor sums
// fail. Measured through the pyramid: 2.9e-4 relative RMS at p = 1 (studio.exr, source 64),
// 5.4e-8 with the direct sum; these levels are small (face <= 8 by the engine's size rule).
inline constexpr double kPhongDirectBelow = 2.0;

struct PhongGatherOptions {
  double cutoff_epsilon = 1e-6;
  GgxPlanOptions plan;  // opening, finest, start face, group side, horizon refinement
};

// theta_c = acos(epsilon^(1/p)) (0 = no cutoff: p == 0 or theta_c >= pi / 2).
double PhongCutoffAngle(double p, double epsilon);
// alpha_eq = min(1, 0.91 / sqrt(p)).
double PhongPlanAlpha(double p);

// Phong level of exponent p >= 0, face size `size`; `directions` (6 size^2 unit vectors in CubeMap
// texel order) or empty for texel centres.
CubeMap PhongGather(DeviceSource& source, double p, int size,
                    const std::vector<glm::dvec3>& directions, const PhongGatherOptions& options,
                    JobControl& control, FilterStats* stats = nullptr);

// GGX level of the hierarchical profile at chosen per-texel directions (for the bent / warp
// fix-ups; GgxGather is the texel-centre form).
CubeMap GgxGatherAt(DeviceSource& source, double alpha, int size,
                    const std::vector<glm::dvec3>& directions, const GgxPlanOptions& options,
                    JobControl& control, FilterStats* stats = nullptr);

}  // namespace probebake::engine::opencl
