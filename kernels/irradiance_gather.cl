// irradiance_gather: the irradiance map of the `hierarchical` profile, one 4x4 tile of output texels
// per work-item (layout and summation: gather_common.clh).
//
// The clamped cosine is linear in omega wherever it is positive, so over any set of source texels
// that lies wholly in the hemisphere around r the reference sums are exact dot products with the
// set's moments:
//     sum_j Omega_j max(0, r.omega_j)     = r . G,     G   = sum_j Omega_j omega_j
//     sum_j Omega_j L_j max(0, r.omega_j) = r . M_c,   M_c = sum_j Omega_j L_c,j omega_j
// (the discrete reference itself, not an approximation of it). The host emits pyramid nodes whole
// where they are on one side of every tile output's horizon and refines nodes that straddle it down
// to a fixed level, where the clamped moments max(0, r . G) and max(0, r . M_c) are used: per
// channel, the node then counts where its radiance centroid lies, so a hot texel just behind the
// horizon inside a straddling node is not counted negatively (or at all), and no output can go
// below 0. Each node is stored as G, the deviation moments D_c = M_c - Lbar_c G and the mean
// radiance Lbar_c, and the kernel sums
//     N_c = max(0, r . E_c + lref_c s) - lref_c max(0, s),  E_c = (Lbar_c - lref_c) G + D_c,
// s = r . G, which is r . M_c - lref_c (r . G) for nodes in the hemisphere (the exact reference
// terms) and exactly zero for a constant input (E_c = 0: both terms are the same product).
#include "gather_common.clh"

kernel void irradiance_gather(global const float16* nodes,  // G, Omega, D_r, Lbar_r, D_g, Lbar_g, D_b, Lbar_b
                              global const uint2* list,     // per tile: node blocks
                              global const uint4* tiles,    // per tile: (-, begin, end, 0)
                              global const float* dirs,     // per tile: 16 x, 16 y, 16 z
                              global const float4* lref,    // per tile: reference radiance
                              const uint tile_base, const uint tile_count,
                              global float* out) {
  // Batches pass their first tile as tile_base (not as a global offset: PoCL would compile
  // another work-group function for every non-zero offset).
  const uint t = tile_base + (uint)get_global_id(0);
  if (t >= tile_count) return;
  const float16 rx = vload16(0, dirs + 48 * t);
  const float16 ry = vload16(1, dirs + 48 * t);
  const float16 rz = vload16(2, dirs + 48 * t);
  const float4 lr = lref[t];
  const uint4 range = tiles[t];
  pb_acc16 acc;
  pb_acc_init(&acc);
  pb_block16 blk;
  pb_block_init(&blk);
  for (uint e = range.y; e < range.z; ++e) {
    const uint2 en = list[e];
    const uint width = pb_width(en), stride = pb_stride(en);
    for (uint row = en.x; row < en.x + width * stride; row += stride) {
      for (uint i = row; i < row + width; ++i) {
        const float16 n = nodes[i];
        const float3 g = n.s012;
        const float3 er = fma((float3)(n.s7 - lr.x), g, n.s456);
        const float3 eg = fma((float3)(n.sb - lr.y), g, n.s89a);
        const float3 eb = fma((float3)(n.sf - lr.z), g, n.scde);
        const float16 s = rx * g.x + ry * g.y + rz * g.z;
        const float16 sp = fmax(s, 0.0f);
        pb_term(&blk, &acc, sp,
                fmax(fma((float16)(lr.x), s, rx * er.x + ry * er.y + rz * er.z), 0.0f) - lr.x * sp,
                fmax(fma((float16)(lr.y), s, rx * eg.x + ry * eg.y + rz * eg.z), 0.0f) - lr.y * sp,
                fmax(fma((float16)(lr.z), s, rx * eb.x + ry * eb.y + rz * eb.z), 0.0f) - lr.z * sp);
      }
    }
  }
  pb_flush(&blk, &acc);
  pb_acc_store(&acc, out + 64 * t);
}
