#include "engine/filters/reference.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace probebake::engine {

SourceTexels MakeSourceTexels(const CubeMap& cube) {
  SourceTexels s;
  const std::size_t n = cube.TexelCount();
  for (auto* v : {&s.x, &s.y, &s.z, &s.omega, &s.r, &s.g, &s.b}) v->resize(n);
  const std::vector<double> omega = FaceSolidAngles(cube.size);
  std::size_t k = 0;
  for (int f = 0; f < kFaceCount; ++f)
    for (int j = 0; j < cube.size; ++j)
      for (int i = 0; i < cube.size; ++i, ++k) {
        const glm::dvec3 d = TexelDirection(f, i, j, cube.size);
        s.x[k] = d.x;
        s.y[k] = d.y;
        s.z[k] = d.z;
        s.omega[k] = omega[static_cast<std::size_t>(j) * cube.size + i];
        const float* t = cube.Texel(f, i, j);
        s.r[k] = t[0];
        s.g[k] = t[1];
        s.b[k] = t[2];
      }
  return s;
}

namespace {

struct Sums {
  double w = 0, r = 0, g = 0, b = 0;
};

// The hot loops are kept branch-free so the compiler vectorises them; target_clones builds an
// AVX2 variant picked at load time on machines that have it.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PROBEBAKE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PROBEBAKE_CLONES
#endif

PROBEBAKE_CLONES Sums GatherCosine(const SourceTexels& s, double rx, double ry, double rz) {
  double w = 0, ar = 0, ag = 0, ab = 0;
  const std::size_t n = s.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double c = rx * s.x[j] + ry * s.y[j] + rz * s.z[j];
    const double wj = s.omega[j] * std::max(c, 0.0);
    w += wj;
    ar += wj * s.r[j];
    ag += wj * s.g[j];
    ab += wj * s.b[j];
  }
  return {w, ar, ag, ab};
}

PROBEBAKE_CLONES Sums GatherGgx(const SourceTexels& s, double rx, double ry, double rz,
                                double alpha2) {
  double w = 0, ar = 0, ag = 0, ab = 0;
  const std::size_t n = s.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double dx = rx - s.x[j], dy = ry - s.y[j], dz = rz - s.z[j];
    const double one_minus_c = 0.5 * (dx * dx + dy * dy + dz * dz);
    const double c = 1.0 - one_minus_c;
    const double den = 0.5 * one_minus_c + alpha2 * (1.0 - 0.5 * one_minus_c);
    // D without its constant alpha^2 / pi, which cancels in the ratio.
    const double wj = s.omega[j] * std::max(c, 0.0) / (den * den);
    w += wj;
    ar += wj * s.r[j];
    ag += wj * s.g[j];
    ab += wj * s.b[j];
  }
  return {w, ar, ag, ab};
}

Sums GatherPhong(const SourceTexels& s, double rx, double ry, double rz, double p) {
  double w = 0, ar = 0, ag = 0, ab = 0;
  const std::size_t n = s.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double c = rx * s.x[j] + ry * s.y[j] + rz * s.z[j];
    if (c <= 0.0) continue;  // exactly zero weight
    const double dx = rx - s.x[j], dy = ry - s.y[j], dz = rz - s.z[j];
    // For c just above 0 the two roundings can give 1 - c a hair above 1, where log1p is NaN:
    // clamp to 1 (the weight is 0 there anyway).
    const double one_minus_c = std::min(0.5 * (dx * dx + dy * dy + dz * dz), 1.0);
    const double wj = s.omega[j] * (p == 0.0 ? 1.0 : std::exp(p * std::log1p(-one_minus_c)));
    w += wj;
    ar += wj * s.r[j];
    ag += wj * s.g[j];
    ab += wj * s.b[j];
  }
  return {w, ar, ag, ab};
}

std::array<double, 3> Nearest(const SourceTexels& s, double rx, double ry, double rz) {
  std::size_t best = 0;
  double best_c = -2.0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    const double c = rx * s.x[j] + ry * s.y[j] + rz * s.z[j];
    if (c > best_c) {
      best_c = c;
      best = j;
    }
  }
  return {s.r[best], s.g[best], s.b[best]};
}

}  // namespace

std::array<double, 3> ReferenceFilterAt(const SourceTexels& src, const ReferenceLobe& lobe,
                                        const glm::dvec3& r) {
  Sums sums;
  switch (lobe.kernel) {
    case ReferenceKernel::kCosine:
      sums = GatherCosine(src, r.x, r.y, r.z);
      break;
    case ReferenceKernel::kGgx:
      sums = GatherGgx(src, r.x, r.y, r.z, lobe.alpha * lobe.alpha);
      break;
    case ReferenceKernel::kPhong:
      sums = GatherPhong(src, r.x, r.y, r.z, lobe.exponent);
      break;
  }
  if (!(sums.w > 0.0) || !std::isfinite(sums.w)) return Nearest(src, r.x, r.y, r.z);
  return {sums.r / sums.w, sums.g / sums.w, sums.b / sums.w};
}

CubeMap ReferenceFilterCube(const SourceTexels& src, const ReferenceLobe& lobe, int size,
                            Executor& executor, JobControl& control, std::string_view stage_name,
                            int stage, int stages) {
  CubeMap out(size);
  const std::vector<glm::dvec3> dirs = CubeDirections(size);
  const std::size_t n = dirs.size();
  const std::size_t batches = std::min<std::size_t>(n, 64);
  for (std::size_t b = 0; b < batches; ++b) {
    control.Check();
    control.Progress(stage_name, stage, stages,
                     static_cast<double>(b) / static_cast<double>(batches));
    const std::size_t begin = n * b / batches, end = n * (b + 1) / batches;
    executor.ParallelFor(end - begin, 16, [&](std::size_t lo, std::size_t hi) {
      for (std::size_t t = begin + lo; t < begin + hi; ++t) {
        const auto v = ReferenceFilterAt(src, lobe, dirs[t]);
        for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[c]);
      }
    });
  }
  control.Check();
  return out;
}

ShCoefficients ReferenceShProject(const SourceTexels& src, int order, Executor& executor) {
  const int count = ShCount(order);
  const std::size_t n = src.size();
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<double>> partial(chunks, std::vector<double>(3 * count, 0.0));
  executor.ParallelFor(chunks, 1, [&](std::size_t lo, std::size_t hi) {
    double basis[ShCount(kMaxShOrder)];
    for (std::size_t ch = lo; ch < hi; ++ch) {
      std::vector<double>& acc = partial[ch];
      const std::size_t end = std::min(n, (ch + 1) * kChunk);
      for (std::size_t j = ch * kChunk; j < end; ++j) {
        EvalShBasis({src.x[j], src.y[j], src.z[j]}, order, basis);
        for (int k = 0; k < count; ++k) {
          const double wy = basis[k] * src.omega[j];
          acc[3 * k] += wy * src.r[j];
          acc[3 * k + 1] += wy * src.g[j];
          acc[3 * k + 2] += wy * src.b[j];
        }
      }
    }
  });
  ShCoefficients sh;
  sh.order = order;
  sh.c.assign(count, {0.0, 0.0, 0.0});
  for (const auto& acc : partial)
    for (int k = 0; k < count; ++k)
      for (int c = 0; c < 3; ++c) sh.c[k][c] += acc[3 * k + c];
  return sh;
}

ReferenceLobe LobeForLevel(const LevelKernel& kernel) {
  ReferenceLobe lobe;
  if (kernel.type == LevelKernel::Type::kGgx) {
    lobe.kernel = ReferenceKernel::kGgx;
    lobe.alpha = kernel.alpha;
  } else {
    lobe.kernel = ReferenceKernel::kPhong;
    lobe.exponent = kernel.exponent;
  }
  return lobe;
}

}  // namespace probebake::engine
