// sh_project: SH projection L_lm = sum_j L_j Y_lm(omega_j) Omega_j of every source texel (sh.h's
// basis: real, orthonormal, no Condon-Shortley phase, index l(l+1)+m), any order <= 8.
//
// One work-item takes `chunk` consecutive texels, 8 at a time in the lanes of a float8, and keeps a
// Neumaier-compensated sum per coefficient, channel and lane (sums with cancelling signs are where
// SH accuracy is lost: docs/formulas.md 10.7). It writes the 8 lane sums of every coefficient and
// channel; the host adds them over lanes and work-items in double.
// Basis, as in sh.cpp: Y_lm = f_lm Q_l^|m|(z) {Re (x+iy)^m for m > 0, 1 for m = 0, Im (x+iy)^|m|
// for m < 0}, with the reduced Legendre recurrence Q_m^m = (2m-1)!!, Q_{m+1}^m = (2m+1) z Q_m^m,
// Q_l^m = ((2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m) / (l-m); f_lm (normalisation, sqrt 2 for m != 0)
// comes from the host in `factor`.
#define PB_MAX_ORDER 8

inline void pb_neumaier8(float8* s, float8* c, float8 x) {
  const float8 t = *s + x;
  *c += select((x - t) + *s, (*s - t) + x, isgreaterequal(fabs(*s), fabs(x)));
  *s = t;
}

kernel void sh_project(global const float* px, global const float* py, global const float* pz,
                       global const float* pw,  // solid angles
                       global const float* pr, global const float* pg, global const float* pb,
                       const uint chunk,          // texels per work-item, a multiple of 8
                       const int order, constant float* factor,  // order^2 normalisation factors
                       global float* out) {       // per work-item: order^2 * 3 * 8 lane sums
  const uint wi = get_global_id(0);
  const int count = order * order;
  float8 sum[PB_MAX_ORDER * PB_MAX_ORDER * 3];
  float8 comp[PB_MAX_ORDER * PB_MAX_ORDER * 3];
  for (int k = 0; k < 3 * count; ++k) sum[k] = comp[k] = (float8)(0.0f);
  float8 q[PB_MAX_ORDER][PB_MAX_ORDER];
  float8 re[PB_MAX_ORDER], im[PB_MAX_ORDER];
  const uint begin = wi * chunk;
  for (uint v = begin; v < begin + chunk; v += 8) {
    const float8 x = vload8(0, px + v), y = vload8(0, py + v), z = vload8(0, pz + v);
    const float8 w = vload8(0, pw + v);
    const float8 lr = vload8(0, pr + v), lg = vload8(0, pg + v), lb = vload8(0, pb + v);
    float dfact = 1.0f;  // (2m-1)!!
    for (int m = 0; m < order; ++m) {
      if (m > 0) dfact *= (float)(2 * m - 1);
      q[m][m] = (float8)(dfact);
      if (m + 1 < order) q[m + 1][m] = (float)(2 * m + 1) * z * dfact;
      for (int l = m + 2; l < order; ++l) {
        q[l][m] = ((float)(2 * l - 1) * z * q[l - 1][m] - (float)(l + m - 1) * q[l - 2][m]) /
                  (float)(l - m);
      }
    }
    re[0] = (float8)(1.0f);
    im[0] = (float8)(0.0f);
    for (int m = 1; m < order; ++m) {
      re[m] = re[m - 1] * x - im[m - 1] * y;
      im[m] = re[m - 1] * y + im[m - 1] * x;
    }
    for (int l = 0; l < order; ++l) {
      for (int m = -l; m <= l; ++m) {
        const int k = l * (l + 1) + m;
        const int am = m < 0 ? -m : m;
        const float8 trig = m > 0 ? re[am] : (m < 0 ? im[am] : (float8)(1.0f));
        const float8 yw = factor[k] * q[l][am] * trig * w;
        pb_neumaier8(&sum[3 * k], &comp[3 * k], yw * lr);
        pb_neumaier8(&sum[3 * k + 1], &comp[3 * k + 1], yw * lg);
        pb_neumaier8(&sum[3 * k + 2], &comp[3 * k + 2], yw * lb);
      }
    }
  }
  global float* o = out + (size_t)wi * (size_t)(count * 3 * 8);
  for (int k = 0; k < 3 * count; ++k) vstore8(sum[k] + comp[k], k, o);
}
