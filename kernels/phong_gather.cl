// phong_gather: one Phong level of the `phong` / `bent_phong` profiles for one 4x4 tile of output
// directions per work-item (layout and summation: gather_common.clh). Same argument list and plan
// as ggx_gather.cl: the host partitions the sphere per tile into source texels near the lobe and
// whole moment-pyramid nodes further away, and drops everything beyond the angular cutoff
// (server/engine/opencl/phong_gather.h).
//
// Point entry at unit d, c = r . d, omc = 1 - c = |r - d|^2 / 2 (exact for unit vectors):
//     K = max(0, c)^p = exp2(p log2(e) log1p(-omc))      (reference.h; (p+1)/2pi cancels)
// A node stands for the sum over its texels; with its centroid d, second moment var and the
// texels spread isotropically about d, second-order Taylor expansion gives
//     sum_j Omega_j K(omega_j) ~= Omega (K(d) + var/4 lap K(d)),
//     lap K = (1 - c^2) K'' - 2 c K'  (Laplace-Beltrami of a function of c),
// with K' = p c^(p-1), K'' = p (p-1) c^(p-2):
//     lap K = p K / c^2 ((p - 1)(1 - c^2) - 2 c^2).
// The packed d.w is var / 4. The corrected weight is clamped at 0; nodes that straddle a horizon
// are refined by the plan where the kernel still matters there (small p).
#include "gather_common.clh"

inline float16 pb_phong_point(float16 omc, float p_log2e, float p) {
  const float16 pw = p == 0.0f ? (float16)(1.0f) : exp2(p_log2e * log1p(-fmin(omc, 1.0f)));
  return select((float16)(0.0f), pw, isless(omc, (float16)(1.0f)));
}

inline float16 pb_phong_node(float16 rx, float16 ry, float16 rz, float4 d, float p_log2e,
                             float p) {
  const float16 omc = pb_one_minus_cos(rx, ry, rz, d.xyz);
  const float16 c = 1.0f - omc;
  const float16 k = pb_phong_point(omc, p_log2e, p);
  const float16 one_minus_c2 = omc * (2.0f - omc);
  const float16 c2 = fmax(c * c, 1e-30f);
  const float16 lap = p * k / c2 * ((p - 1.0f) * one_minus_c2 - 2.0f * c * c);
  const float16 kt = fma((float16)(d.w), lap, k);
  return select((float16)(0.0f), fmax(kt, 0.0f), isgreater(c, 0.0f));
}

kernel void phong_gather(global const float8* texels,  // level-0 texels: x, y, z, Omega, r, g, b, 0
                         global const float4* nodes,   // 3 per node: (geo dir, var/4), (lum dir, var/4), (Omega, L)
                         global const uint2* list,     // per tile: texel blocks, then node blocks
                         global const uint4* tiles,    // per tile: (texel begin, node begin, node end, 0)
                         global const float* dirs,     // per tile: 16 x, 16 y, 16 z
                         global const float4* lref,    // per tile: reference radiance
                         const float p, const uint tile_base, const uint tile_count,
                         global float* out) {
  const uint t = tile_base + (uint)get_global_id(0);
  if (t >= tile_count) return;
  const float p_log2e = p * M_LOG2E_F;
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
        const float16 w = s.s3 * pb_phong_point(omc, p_log2e, p);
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
        const float16 wg = m.x * pb_phong_node(rx, ry, rz, geo, p_log2e, p);
        const float16 wl = m.x * pb_phong_node(rx, ry, rz, lum, p_log2e, p);
        pb_term(&blk, &acc, wg, wl * (m.y - lr.x), wl * (m.z - lr.y), wl * (m.w - lr.z));
      }
    }
  }
  pb_flush(&blk, &acc);
  pb_acc_store(&acc, out + 64 * t);
}
