// Edge fix-ups for targets without seamless cube filtering (docs/formulas.md 7.1-7.3, the talk's
// S29-S36): the value-space blends `blend` and `blend2`, applied to a filtered level, and the
// direction transforms `bent` and `warp`, which change the direction each output texel is
// filtered for (the filters use FixupFilterDirections instead of texel centres). `warp` also
// changes what a texel position means, so a runtime lookup must transform its coordinates
// (FixupLookupCoords); the others are looked up as usual.
//
// Cube topology. The 12 edges and 8 corners are derived from the face table of CONVENTIONS (via
// FaceCoordsToVector / VectorToFaceCoords), not typed in: for each face side, the points just
// outside the side are mapped to the neighbouring face, which gives the neighbour's side and
// whether the along-edge index runs the other way there. Along-edge index k and depth d (0 = the
// edge row) address texels per side:
//   kTop    (j = 0):      (i, j) = (k, d)          kBottom (j = S-1): (k, S-1-d)
//   kLeft   (i = 0):      (i, j) = (d, k)          kRight  (i = S-1): (S-1-d, k)
// Texel (k, d) on side A is paired with (reversed ? S-1-k : k, d) on side B; a pair has nearly the
// same direction (edge_fixup_test checks they are mutual nearest neighbours across the edge).
//
// blend (tri-Ace "blend 50 %", CubeMapGen's fixup of width 1):
//   edge texel pairs (k = 1 .. S-2) <- their mean; the 3 texels at each cube corner <- their mean;
//   a 1x1 level <- the mean of its six faces.
// blend2 (tri-Ace "blend 2 texels by 1/4 and 3/4, same approach as CubeMapGen"; width
//   W = min(2, S/2), so S = 2, 3 fall back to blend). Depth 0 as blend. Depth 1, from the values
//   before any change, at k = 2 .. S-3 (the depth-1 texels diagonally next to a cube corner,
//   k = 1 and S-2, lie on two edges and have two mirror partners: they are kept):
//     kAverageLinear (default; CubeMapGen AVERAGE_LINEAR, width 2):  a1' = 1/2 a1 + 1/4 (a0 + b0)
//     kMirrorPair (docs/formulas.md 7.1 reading (2)):                      a1' = 3/4 a1 + 1/4 b1
//   Why the default: the slope jump of docs/formulas.md 7.4 at a position is (a0' - a1') - (b1' -
//   b0') = a0' + b0' - a1' - b1'. Blend keeps a0 + b0, and the mirror pair keeps a1 + b1, so the
//   mirror reading leaves S1 exactly where blend (and none) had it; AVERAGE_LINEAR replaces a1 + b1
//   by (a1 + b1)/2 + (a0 + b0)/2 and halves it. Only that reading does what the talk wants from
//   blend2 ("reduce gradation velocity variation"), and it is CubeMapGen's. Both are selectable
//   and measured (seams_test's table); both cost accuracy against the reference near edges.
// bent (ModifiedCubeMapGen CP_FIXUP_BENT, tri-Ace's bent Phong kernel): the direction through
//   texel (i, j) is turned away from the face axis, along the great circle through the axis, by
//     beta = t beta_max,   t = max(|2i/(S-1) - 1|, |2j/(S-1) - 1|)  (0 at the centre, 1 at edges)
//     beta_max = f(S) * 2 A_c,  A_c = angle(cube corner, corner texel centre)
//   2 A_c is the talk's target angle (between the normals of two adjacent faces' edge texels at a
//   corner). f(S) = lerp(fraction_small_radius, fraction_large_radius, w),
//   w = clamp(1 - (log2(min(S, 128)) - 1) / 6, 0, 1), i.e. small faces (large blur radius) use the
//   large fraction, as ModifiedCubeMapGen does (it uses 25 % .. 50 %; the talk 50 % .. 100 %).
// warp (nvtt / Castano 2012, ModifiedCubeMapGen CP_FIXUP_WARP, cmft): each face coordinate of a
//   texel centre u in [-(1 - 1/S), 1 - 1/S] is stretched to u' = a u^3 + u, a = S^2 / (S - 1)^3,
//   so edge texel centres land exactly on the edge (a (1 - 1/S)^3 + 1 - 1/S = 1) and the paired
//   texels of two faces get the same direction. The runtime must invert it per coordinate:
//   u = warp^-1(x), solved by Newton (monotone: f'(u) = 3 a u^2 + 1 >= 1), see WarpInverse.
// At S = 1 bent and warp are undefined (a single texel per face); every fix-up except none then
// averages the six faces, as CubeMapGen does.
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <string_view>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/job/job.h"

namespace probebake::engine {

enum class EdgeSide : int { kTop = 0, kBottom = 1, kLeft = 2, kRight = 3 };

struct CubeEdge {
  int face_a = 0;
  EdgeSide side_a = EdgeSide::kTop;
  int face_b = 0;
  EdgeSide side_b = EdgeSide::kTop;
  bool reversed = false;  // along-edge index k on A is S-1-k on B
};

// The 12 edges, each once (face_a < face_b), in order of (face_a, side_a).
std::array<CubeEdge, 12> BuildCubeEdges();

// Texel of `side` of `face` at along-edge index k and depth d (table above).
TexelAddress EdgeTexel(int face, EdgeSide side, int k, int depth, int size);

struct EdgeTexelPair {
  TexelAddress a;
  TexelAddress b;
};
EdgeTexelPair PairAcrossEdge(const CubeEdge& edge, int k, int depth, int size);

// A face's corner: ci = 0 means i = 0, 1 means i = S-1 (likewise cj for j).
struct FaceCorner {
  int face = 0;
  int ci = 0;
  int cj = 0;
};
// The 8 cube corners, each with the corner texels of its 3 faces.
std::array<std::array<FaceCorner, 3>, 8> BuildCubeCorners();

enum class Blend2Variant { kMirrorPair, kAverageLinear };

// Fractions of the talk's target angle 2 A_c used by bent (see the file comment).
struct BentOptions {
  double fraction_small_radius = 0.25;  // at S >= 128
  double fraction_large_radius = 0.5;   // at S = 2
};
inline constexpr BentOptions kBentModifiedCubeMapGen{0.25, 0.5};
inline constexpr BentOptions kBentTriAce{0.5, 1.0};

struct EdgeFixupOptions {
  Blend2Variant blend2 = Blend2Variant::kAverageLinear;
  BentOptions bent = kBentModifiedCubeMapGen;
};

// The value-space part of a fix-up, applied to a filtered level in place: blend and blend2 as
// above; for any fix-up but none a 1x1 level becomes the mean of its six faces.
void ApplyEdgeFixup(CubeMap& level, EdgeFixup fixup, const EdgeFixupOptions& options = {});

// ---- bent ----
double CornerTexelAngle(int size);                          // A_c
double BentFraction(int size, const BentOptions& options);  // f(S)
double BentMaxAngle(int size, const BentOptions& options);  // beta_max = f(S) 2 A_c
glm::dvec3 BentTexelDirection(int face, int i, int j, int size, const BentOptions& options);

// ---- warp ----
double WarpCoefficient(int size);  // a = S^2 / (S - 1)^3, size >= 2
double WarpForward(double u, int size);
// Solves a u^3 + u = x. newton_steps < 0 iterates to convergence (|du| < 1e-15, at most 30
// steps); otherwise exactly that many steps from the start u0 = x (1 - 1/S), which is exact at
// x = 0 and x = +-1: the form a shader would use. The error left after k steps is measured in
// edge_fixup_test (in texels).
double WarpInverse(double x, int size, int newton_steps = -1);
glm::dvec3 WarpTexelDirection(int face, int i, int j, int size);

// The direction each texel of a level of face size `size` is filtered for, in CubeMap texel
// order: texel centres for none / blend / blend2, transformed for bent / warp. Unit vectors.
std::vector<glm::dvec3> FixupFilterDirections(EdgeFixup fixup, int size,
                                              const EdgeFixupOptions& options = {});

// The reference profile with a fix-up: every texel filtered by ReferenceFilterAt at its
// FixupFilterDirections direction, then ApplyEdgeFixup. Same batching, progress and cancellation
// as ReferenceFilterCube (reference.h), which it equals for EdgeFixup::kNone.
CubeMap ReferenceFilterCubeWithFixup(const SourceTexels& src, const ReferenceLobe& lobe, int size,
                                     EdgeFixup fixup, const EdgeFixupOptions& options,
                                     Executor& executor, JobControl& control,
                                     std::string_view stage_name, int stage, int stages);

// The runtime lookup for a direction: the face and the face coordinates a per-face bilinear
// fetch must use (coordinates inverse-warped for warp, unchanged otherwise).
FaceCoords FixupLookupCoords(EdgeFixup fixup, const glm::dvec3& d, int size, int newton_steps = -1);

}  // namespace probebake::engine
