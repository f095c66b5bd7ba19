// brute_force: the `reference` definition in float32 on the device (the `brute_force` profile):
// every source texel, direction at its centre, weight = exact solid angle x kernel, divided by the
// weight sum; one 4x4 tile of output directions per work-item (layout and compensated summation:
// gather_common.clh). Kernels, with omc = 1 - c = |r - omega|^2 / 2 (exact for unit vectors) and
// the horizon test on the dot product r . omega, as in the reference (reference.cpp), so texels
// lying exactly on an output's horizon are left out in both:
//   kind 0, cosine:   max(0, r . omega)
//   kind 1, ggx:      max(0, 1 - omc) / den^2, den = alpha^2 + omc (1 - alpha^2) / 2 (ggx_gather.cl)
//   kind 2, phong(p): exp2(p log2(e) log1p(-omc)) where r . omega > 0 (log1p keeps the small-angle
//                     weights accurate where log2(1 - omc) would round omc away; omc is clamped
//                     to 1, which rounding can exceed beside the horizon, where log1p is NaN)
#include "gather_common.clh"

// r . omega with a rounding after every operation (no fused multiply-add), like the reference's
// double sum: where that sum is exactly 0 by symmetry (a texel on an output's horizon), this one is
// exactly 0 too, so both leave the texel out.
inline float16 pb_dot_unfused(float16 rx, float16 ry, float16 rz, float3 d) {
#pragma OPENCL FP_CONTRACT OFF
  const float16 xx = rx * d.x, yy = ry * d.y, zz = rz * d.z;
  return (xx + yy) + zz;
}

kernel void brute_force(global const float8* texels,  // x, y, z, Omega, r, g, b, 0
                        const uint texel_count,
                        global const float* dirs,     // per tile: 16 x, 16 y, 16 z
                        global const float4* lref,    // per tile: reference radiance
                        const int kind, const float param, const uint tile_base,
                        const uint tile_count,
                        global float* out) {
  // Batches pass their first tile as tile_base (not as a global offset: PoCL would compile
  // another work-group function for every non-zero offset).
  const uint t = tile_base + (uint)get_global_id(0);
  if (t >= tile_count) return;
  const float16 rx = vload16(0, dirs + 48 * t);
  const float16 ry = vload16(1, dirs + 48 * t);
  const float16 rz = vload16(2, dirs + 48 * t);
  const float4 lr = lref[t];
  const float alpha2 = param;
  const float b = 0.5f * (1.0f - alpha2);
  const float p_log2e = param * M_LOG2E_F;
  pb_acc16 acc;
  pb_acc_init(&acc);
  pb_block16 blk;
  pb_block_init(&blk);
  for (uint e = 0; e < texel_count; ++e) {
    const float8 s = texels[e];
    const float16 omc = pb_one_minus_cos(rx, ry, rz, s.s012);
    const float16 c = 1.0f - omc;
    const float16 dot = pb_dot_unfused(rx, ry, rz, s.s012);
    float16 k;
    if (kind == 0) {
      k = fmax(dot, 0.0f);
    } else if (kind == 1) {
      const float16 q = 1.0f / fma(omc, (float16)(b), (float16)(alpha2));
      k = fmax(c, 0.0f) * q * q;
    } else {
      const float16 pw = param == 0.0f ? (float16)(1.0f) : exp2(p_log2e * log1p(-fmin(omc, 1.0f)));
      k = select((float16)(0.0f), pw, isgreater(dot, (float16)(0.0f)));
    }
    const float16 w = s.s3 * k;
    pb_term(&blk, &acc, w, w * (s.s4 - lr.x), w * (s.s5 - lr.y), w * (s.s6 - lr.z));
  }
  pb_flush(&blk, &acc);
  pb_acc_store(&acc, out + 64 * t);
}
