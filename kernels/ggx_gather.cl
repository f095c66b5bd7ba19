// ggx_gather: the GGX level of the `hierarchical` profile for one 4x4 tile of output texels per
// work-item (layout and summation: gather_common.clh).
//
// The host partitions the sphere, per tile, into source texels (near the lobe) and whole nodes of
// the solid-angle mip pyramid (further away), so every source texel is counted exactly once
// (server/engine/hierarchy/gather_plan.h). Weight of a point entry at unit d (reference.h):
//     K = max(0, c) / den^2,  den = alpha^2 + (1 - c) (1 - alpha^2) / 2,  c = r . d
// (D(h) max(0, r.l) without its constant alpha^2 / pi, which cancels in the ratio; the form of den
// is (r.h)^2 (alpha^2 - 1) + 1 with (r.h)^2 = (1 + c) / 2). A node stands for the sum over its
// texels; with a centroid d of the node (first moment: no first-order term), its second moment
// var = E|omega - d|^2 and assuming the texels spread isotropically about d, Taylor expansion to
// second order gives
//     sum_j Omega_j K(omega_j) ~= Omega (K(d) + var / 4 * lap K(d)),
//     lap K = (1 - c^2) K'' - 2 c K'   (Laplace-Beltrami of a function of c on the unit sphere),
// K' = q^2 + 2 b c q^3, K'' = 4 b q^3 + 6 b^2 c q^4 with q = 1 / den, b = (1 - alpha^2) / 2, so
//     K~ = q^2 (c + var/4 ((1 - c^2) u (4 + 6 c u) - 2 c (1 + 2 c u))),  u = b q.
// The weight sum uses the node's geometric (solid-angle) centroid and spread; the radiance term
// uses its luminance-weighted centroid and spread, so a sun inside a node stays where it is.
#include "gather_common.clh"

inline float16 pb_ggx_node(float16 rx, float16 ry, float16 rz, float4 d, float alpha2, float b) {
  const float16 omc = pb_one_minus_cos(rx, ry, rz, d.xyz);
  const float16 c = 1.0f - omc;
  const float16 q = 1.0f / fma(omc, (float16)(b), (float16)(alpha2));
  const float16 u = b * q;
  const float16 cu = c * u;
  const float16 one_minus_c2 = omc * (2.0f - omc);
  const float16 bracket = one_minus_c2 * u * (4.0f + 6.0f * cu) - 2.0f * c * (1.0f + 2.0f * cu);
  const float16 k = q * q * fma((float16)(d.w), bracket, c);
  return select((float16)(0.0f), fmax(k, 0.0f), isgreater(c, 0.0f));
}

kernel void ggx_gather(global const float8* texels,  // level-0 texels: x, y, z, Omega, r, g, b, 0
                       global const float4* nodes,   // 3 per node: (geo dir, var/4), (lum dir, var/4), (Omega, L)
                       global const uint2* list,     // per tile: texel blocks, then node blocks
                       global const uint4* tiles,    // per tile: (texel begin, node begin, node end, 0)
                       global const float* dirs,     // per tile: 16 x, 16 y, 16 z
                       global const float4* lref,    // per tile: reference radiance
                       const float alpha2, const uint tile_base, const uint tile_count,
                       global float* out) {
  // Batches pass their first tile as tile_base (not as a global offset: PoCL would compile
  // another work-group function for every non-zero offset).
  const uint t = tile_base + (uint)get_global_id(0);
  if (t >= tile_count) return;
  const float b = 0.5f * (1.0f - alpha2);
  const float16 rx = vload16(0, dirs + 48 * t);
  const float16 ry = vload16(1, dirs + 48 * t);
  const float16 rz = vload16(2, dirs + 48 * t);
  const float4 lr = lref[t];
  const uint4 range = tiles[t];
  pb_acc16 acc;
  pb_acc_init(&acc);
  pb_block16 blk;
  pb_block_init(&blk);

  // Source texels: points, no spread.
  for (uint e = range.x; e < range.y; ++e) {
    const uint2 en = list[e];
    const uint width = pb_width(en), stride = pb_stride(en);
    for (uint row = en.x; row < en.x + width * stride; row += stride) {
      for (uint i = row; i < row + width; ++i) {
        const float8 s = texels[i];
        const float16 omc = pb_one_minus_cos(rx, ry, rz, s.s012);
        const float16 c = 1.0f - omc;
        const float16 q = 1.0f / fma(omc, (float16)(b), (float16)(alpha2));
        const float16 w = s.s3 * fmax(c, 0.0f) * q * q;
        pb_term(&blk, &acc, w, w * (s.s4 - lr.x), w * (s.s5 - lr.y), w * (s.s6 - lr.z));
      }
    }
  }
  // Pyramid nodes: second-order corrected.
  for (uint e = range.y; e < range.z; ++e) {
    const uint2 en = list[e];
    const uint width = pb_width(en), stride = pb_stride(en);
    for (uint row = en.x; row < en.x + width * stride; row += stride) {
      for (uint i = row; i < row + width; ++i) {
        const float4 geo = nodes[3 * i], lum = nodes[3 * i + 1], m = nodes[3 * i + 2];
        const float16 wg = m.x * pb_ggx_node(rx, ry, rz, geo, alpha2, b);
        const float16 wl = m.x * pb_ggx_node(rx, ry, rz, lum, alpha2, b);
        pb_term(&blk, &acc, wg, wl * (m.y - lr.x), wl * (m.z - lr.y), wl * (m.w - lr.z));
      }
    }
  }
  pb_flush(&blk, &acc);
  pb_acc_store(&acc, out + 64 * t);
}
