// Host side of the `hierarchical` profile: the moment pyramid of a source cube and, per 4x4 tile of
// output texels, the partition of the sphere the tile's kernel sums over.
//
// Pyramid: level 0 is the source (face size N0), level k has face size N0 >> k (down to the first
// odd size); node (k, f, i, j) covers the 2^k x 2^k source texels below it. For each node we keep
// exact sums over its texels (double, then rounded once): Omega = sum Omega_j, S_c = sum Omega_j
// L_c,j, the solid-angle moment G = sum Omega_j omega_j, the luminance moment M = sum Omega_j Y_j
// omega_j (Y = Rec. 709 luminance) and, for irradiance, the channel moments M_c = sum Omega_j
// L_c,j omega_j. From them: the node's mean radiance Lbar = S / Omega, its geometric centroid
// G/|G| with spread var_g = E|omega - centroid|^2 = 2 (1 - |G| / Omega), and its luminance
// centroid M/|M| with var_l = 2 (1 - |M| / S_Y) (for unit omega, |omega - d|^2 = 2 - 2 omega.d).
//
// Partition (a tree walk per tile, deterministic): starting from every node of a coarse level, a
// node is dropped when it lies wholly beyond the horizon of every output direction of the tile
// (all its weights are exactly 0 in the reference), used whole when the kernel is smooth enough
// over it, and otherwise replaced by its four children. Each source texel is therefore counted
// once or not at all, exactly as in the reference sum. Angular tests use bounding caps: a tile's
// (centre of its output directions, largest angle to a tile corner) and a node's (geometric
// centre, largest angle to a node corner); the angle between any output r of the tile and any
// point of the node lies in [theta - t - rho, theta + t + rho].
//   GGX: a node is used whole when theta - t - rho > 2 opening rho (its distance from every output
//        exceeds `opening` node diameters), or when it is at the finest level m0 allowed for the
//        lobe; texels (level 0) go to a separate list (no spread, cheaper kernel path).
//   Cosine: a node is used whole when it is wholly inside every tile output's hemisphere (the
//        moment sums are then exact); nodes straddling a horizon are refined down to level mh.
#pragma once

#include <cstdint>
#include <glm/vec3.hpp>
#include <vector>

#include "engine/base/executor.h"
#include "engine/base/host_memory.h"
#include "engine/cubemap/cubemap.h"

namespace probebake::engine::opencl {

inline constexpr int kTileSide = 4;  // output tile of kTileSide^2 = 16 texels (one float16)
inline constexpr int kTileLanes = kTileSide * kTileSide;

struct MomentPyramid {
  int source_size = 0;
  std::vector<int> sizes;           // face size per level
  std::vector<std::size_t> offset;  // first node of each level; offset.back() = node count
  // Node data for the device, for levels >= node_first (level 0 is the source cube itself):
  // pack index = Index(k, f, i, j) - offset[node_first].
  int node_first = 0;
  HostVector<float> ggx;  // 12 per node: geo dir, var_g/4, lum dir, var_l/4, Omega, Lbar rgb
  // Irradiance node data for levels >= cosine_first (-1: none): index Index(...) -
  // offset[cosine_first].
  int cosine_first = -1;
  HostVector<float> cosine;         // 16 per node: G, Omega, D_r, Lbar_r, D_g, Lbar_g, D_b, Lbar_b
  HostVector<float> min_radiance;   // 3 per packed node: smallest texel radiance below it
  HostVector<float> centre;         // 3 per node of every level: geometric centre (unit)
  const CubeMap* source = nullptr;  // level 0 (must outlive the pyramid)
  // Per level and face-local texel (i, j) (identical on all six faces): bounding-cap radius, and
  // its smallest value per level.
  std::vector<std::vector<float>> radius;
  std::vector<float> min_radius;
  bool has_cosine() const { return cosine_first >= 0; }

  int levels() const { return static_cast<int>(sizes.size()); }
  std::size_t Index(int k, int f, int i, int j) const {
    const std::size_t s = static_cast<std::size_t>(sizes[k]);
    return offset[k] + (static_cast<std::size_t>(f) * s + j) * s + i;
  }
  std::size_t PackIndex(int k, int f, int i, int j) const {
    return Index(k, f, i, j) - offset[node_first];
  }
  // The level whose face size is the largest one <= face (the coarsest level if none is).
  int LevelForFace(int face) const;
};

// Builds every level of `source`. cosine_face > 0 also fills the irradiance node data of every
// level of face size <= cosine_face (IrradiancePlanOptions::terminator_face: the finest level the
// irradiance plan uses).
MomentPyramid BuildMomentPyramid(const CubeMap& source, int cosine_face, Executor& executor);

// The tiles of an output cube of face size `size`: 4x4 texels each (one work-item), gathered in
// groups of up to group_side x group_side tiles that share one partition (one tree walk), in order
// face, group row, group column, then tile row, tile column within the group. Larger groups cost
// fewer walks and list entries but a more conservative partition (more terms per output).
struct TileSet {
  int size = 0;
  std::vector<int> face, i0, j0;     // per tile: face and first texel (i0 < 0: direction tiles)
  HostVector<float> dirs;            // 48 per tile: 16 x, 16 y, 16 z (unused lanes repeat a texel)
  std::vector<std::uint32_t> group;  // per tile: its group
  std::vector<glm::dvec3> centre;    // per group: bounding cap of its output directions
  std::vector<double> radius;
  std::size_t count() const { return face.size(); }
  std::size_t groups() const { return centre.size(); }
  // Output texel (face, i, j) of lane `lane` of tile `t`, or false for an unused lane.
  bool Lane(std::size_t t, int lane, int* f, int* i, int* j) const;
};
TileSet MakeTileSet(int size, int group_side = 2);
// Tiles holding arbitrary directions (16 per tile, the last tile padded; one group per tile), for
// sampled evaluation.
TileSet MakeDirectionTiles(const std::vector<glm::dvec3>& dirs);

struct GgxPlanOptions {
  double opening = 1.5;  // a node is used whole beyond `opening` node diameters from the tile
  double finest =
      0.25;  // finest level m0: largest k with texel size 2 / (N0 >> k) <= finest * 2 alpha
  int start_face = 16;  // the walk starts from every node of this face size (or the coarsest level)
  int group_side = 2;   // tiles per group side (MakeTileSet)
  // The kernel has a kink at every output's horizon (the max(0, r.l) factor) that a Taylor sum
  // over a node cannot follow: nodes straddling a horizon are refined down to horizon_face when
  // the kernel's slope there relative to its peak, (2 alpha^2 / (1 + alpha^2))^2, exceeds
  // horizon_weight (alpha > ~0.07 at 1e-4; alpha = 1 is the clamped cosine itself).
  double horizon_weight = 1e-4;
  int horizon_face = 32;
  // Angular cutoff (radians, 0 = none): a node farther than this from every output of the tile
  // is dropped (the Phong profiles, engine/opencl/phong_gather.h, whose kernel is below a stated
  // fraction of its peak there).
  double cutoff_angle = 0.0;
};

struct IrradiancePlanOptions {
  int terminator_face = 64;  // nodes straddling a horizon are refined down to this face size
  int start_face = 4;
  int group_side = 2;
};

// Plans for an error budget (docs/opencl.md, "Error budget"): the options of the cheapest plan
// whose modelled error, relative RMS of the output against the reference, is at most
// `tolerance`, and that modelled error. The model has two terms, each the leading remainder of the
// node approximation, with constants measured on the bundled probes and the hard cases
// (tests/unit/opencl_budget_test.cpp checks the bakes against the float64 reference):
//   GGX, near the lobe: a node of the finest level m0 (texel size h) used whole where the kernel
//       is curved: the anisotropic part of its second moment, which the isotropic correction
//       var/4 Laplacian K does not follow, gives a relative error C_near (h / 2 alpha)^2
//       (0 at m0 = 0: source texels are exact points); C_near grows with the lobe, as
//       sqrt(alpha) over the measured chain.
//   GGX, far from it: a node used whole at s = 1 + 2 opening of its radii from every output of
//       the tile: the same remainder with the kernel's curvature ~ 1 / theta^2 there, so
//       C_far / s^2, independent of the level (each level is used at the same s).
//   Irradiance: nodes straddling an output's horizon (refined to face T) use the clamped moment,
//       wrong by at most the part of the node below the horizon, in a band as wide as the node:
//       C_horizon (2 / T)^2.
//   GGX, at the horizon (lobes with weight there, GgxPlanOptions::horizon_weight): the irradiance
//       term times the kernel's relative slope at the horizon, 2 alpha^2 / (1 + alpha^2); the
//       horizon face F takes at most a quarter of the budget.
// The finest level takes at most three quarters of the rest (the coarsest m0 that fits), the
// opening what is left.
struct GgxBudgetPlan {
  GgxPlanOptions options;
  int finest_level = 0;    // m0
  double predicted = 0.0;  // the modelled error
};
GgxBudgetPlan GgxPlanForTolerance(double tolerance, double alpha, int source_size);

struct IrradianceBudgetPlan {
  IrradiancePlanOptions options;
  double predicted = 0.0;
};
IrradianceBudgetPlan IrradiancePlanForTolerance(double tolerance, int source_size);

// Per tile, a list of entries, each a square block of w x w entries of one level (rows `stride`
// apart): two uints (base, w << 16 | stride). list[begin .. middle) are source texels (base =
// CubeMap texel index, stride = N0), list[middle .. end) are pyramid nodes (base = pack index,
// stride = that level's face size). Blocks let a fully refined region cost one list entry.
struct GatherPlan {
  HostVector<std::uint32_t> list;    // 2 per entry
  HostVector<std::uint32_t> ranges;  // 4 per tile: begin, middle, end (in entries), 0
  // 4 per tile: the reference radiance lref (rgb, 0) that the kernels subtract: per channel the
  // smallest mean radiance among the tile's entries, so every radiance term is >= 0 (no
  // cancellation; see gather_common.clh) and a constant input gives exactly zero terms.
  HostVector<float> lref;
  int finest_level = 0;
  std::size_t terms = 0;        // texels and nodes summed per output lane, over all tiles
  std::size_t texel_terms = 0;  // of which source texels (the cheaper kernel path)
  std::size_t pairs() const { return terms * kTileLanes; }
};

GatherPlan BuildGgxPlan(const MomentPyramid& pyramid, const TileSet& tiles, double alpha,
                        const GgxPlanOptions& options, Executor& executor);
GatherPlan BuildIrradiancePlan(const MomentPyramid& pyramid, const TileSet& tiles,
                               const IrradiancePlanOptions& options, Executor& executor);

}  // namespace probebake::engine::opencl
