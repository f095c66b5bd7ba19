// The `hierarchical` GGX profile (engine/opencl/gather_plan.h, kernels/ggx_gather.cl) against the
// float64 reference (engine/reference.h) on the probes of tests/data and on synthetic hard cases.
//
// Metric: relative RMS = sqrt(sum (out - ref)^2 / sum ref^2) over the RGB values of the compared
// texels (every texel of small levels, a fixed random subset of larger ones).
//
// Bounds. The profile promises 0.5 % relative RMS per level (README, "Profiles"); that is the
// bound on real probes. Where it comes from: outputs are exact sums over source texels near the
// lobe and second-order Taylor sums over pyramid nodes further away. A node is used whole only
// when its distance exceeds (1 + 2 * 1.5) = 4 node radii from every output of the tile, where the
// kernel's relative third derivative times rho^3 is at most ~(rho / theta)^3 * O(10) ~ 0.15 of
// the node's own weight in the worst (sun-in-node) case, and ~ (rho/theta)^2 / 6 < 1 % for smooth
// content; the far weight fraction is itself small, which leaves the measured 1e-4 .. 1.5e-3 on
// the probes (benchmark table in the README). Constant input is exact: every radiance term is
// (L - lref) with lref = the smallest radiance of the tile's entries = the constant, i.e. 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/geometric.hpp>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "engine/cubemap.h"
#include "engine/executor.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/probe.h"
#include "engine/reference.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

namespace fs = std::filesystem;

using test_support::TestRuntime;

using test_support::TestExecutor;

// Real probes from tests/data at face size `face`; a synthetic sky with a sun if there are none.
std::vector<std::pair<std::string, CubeMap>> TestProbes(int face) {
  std::vector<std::pair<std::string, CubeMap>> out;
  const fs::path dir = PROBEBAKE_TEST_DATA;
  std::error_code ec;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".exr" || e.path().extension() == ".hdr") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    InputOptions io;
    io.face_size = face;
    const auto bytes = ReadFileBytes(f.string(), {});
    Probe p = LoadProbe(bytes, io, {}, f.string());
    if (p.layout == Layout::kLatLong) out.emplace_back(f.filename().string(), std::move(p.cube));
  }
  if (out.empty()) {
    // Sky: blue above, brown below, a 2-degree sun of 5e3 (rasterised with 8x8 sub-samples).
    CubeMap c(face);
    const glm::dvec3 sun = glm::normalize(glm::dvec3(0.3, 0.6, -0.74));
    const double cos_sun = std::cos(2.0 * std::numbers::pi / 180.0);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < face; ++j)
        for (int i = 0; i < face; ++i) {
          const glm::dvec3 d = TexelDirection(f, i, j, face);
          float* t = c.Texel(f, i, j);
          const double up = std::max(0.0, d.y);
          t[0] = static_cast<float>(0.3 + 0.4 * up + 0.2 * (d.y < 0));
          t[1] = static_cast<float>(0.4 + 0.6 * up + 0.1 * (d.y < 0));
          t[2] = static_cast<float>(0.5 + 1.2 * up);
          int inside = 0;
          for (int sj = 0; sj < 8; ++sj)
            for (int si = 0; si < 8; ++si) {
              const glm::dvec3 s =
                  glm::normalize(FaceCoordsToVector(f, 2.0 * (i + (si + 0.5) / 8) / face - 1.0,
                                                    2.0 * (j + (sj + 0.5) / 8) / face - 1.0));
              inside += glm::dot(s, sun) >= cos_sun;
            }
          for (int k = 0; k < 3; ++k) t[k] += static_cast<float>(5e3 * inside / 64.0);
        }
    out.emplace_back("synthetic sky", std::move(c));
  }
  return out;
}

// Output texel indices: all of them for small cubes, else `count` fixed random ones.
std::vector<std::size_t> Texels(int size, std::size_t count) {
  const std::size_t n = std::size_t{6} * size * size;
  std::vector<std::size_t> t;
  if (n <= count) {
    for (std::size_t k = 0; k < n; ++k) t.push_back(k);
    return t;
  }
  std::mt19937 rng(12345u + static_cast<unsigned>(size));
  std::uniform_int_distribution<std::size_t> u(0, n - 1);
  for (std::size_t k = 0; k < count; ++k) t.push_back(u(rng));
  return t;
}

struct Error {
  double rel_rms = 0, worst_texel = 0;
};

Error Compare(const CubeMap& out, const SourceTexels& src, const ReferenceLobe& lobe,
              const std::vector<std::size_t>& texels) {
  const std::vector<glm::dvec3> dirs = CubeDirections(out.size);
  double e2 = 0, r2 = 0, worst = 0;
  for (std::size_t t : texels) {
    const auto ref = ReferenceFilterAt(src, lobe, dirs[t]);
    double te = 0, tr = 0;
    for (int c = 0; c < 3; ++c) {
      const double d = out.texels[t * 3 + c] - ref[c];
      te += d * d;
      tr += ref[c] * ref[c];
    }
    e2 += te;
    r2 += tr;
    if (tr > 0) worst = std::max(worst, std::sqrt(te / tr));
  }
  return {std::sqrt(e2 / r2), worst};
}

bool AllFinite(const CubeMap& c) {
  return std::all_of(c.texels.begin(), c.texels.end(), [](float v) { return std::isfinite(v); });
}

constexpr double kProfileBound = 5e-3;  // the profile's promise: 0.5 % relative RMS per level

TEST(OpenClGgx, ProbesWithinProfileBound) {
  NullJobControl control;
  // Source 64: levels from near-mirror to rough, down to 2x2 and 1x1.
  const struct {
    double roughness;
    int size;
  } levels[] = {{0.1, 32}, {0.2, 32}, {0.35, 16}, {0.5, 8}, {0.75, 4}, {1.0, 2}, {1.0, 1}};
  for (auto& [name, cube] : TestProbes(64)) {
    const SourceTexels src = MakeSourceTexels(cube);
    opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
    for (const auto& l : levels) {
      const double alpha = l.roughness * l.roughness;
      const CubeMap out =
          opencl::GgxGather(device, alpha, l.size, opencl::GgxPlanOptions{}, control);
      ASSERT_TRUE(AllFinite(out));
      const Error e =
          Compare(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(l.size, 96));
      std::printf(
          "hierarchical ggx %-16s roughness %.2f size %2d: relative RMS %.2e (worst texel %.2e)\n",
          name.c_str(), l.roughness, l.size, e.rel_rms, e.worst_texel);
      EXPECT_LT(e.rel_rms, kProfileBound) << name << " roughness " << l.roughness << " size "
                                          << l.size << " worst " << e.worst_texel;
    }
  }
}

TEST(OpenClGgx, ConstantInputIsExact) {
  NullJobControl control;
  CubeMap cube(32);
  for (float& v : cube.texels) v = 0.7123f;
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (double r : {0.05, 0.3, 1.0}) {
    for (int size : {32, 7, 2, 1}) {
      const CubeMap out = opencl::GgxGather(device, r * r, size, opencl::GgxPlanOptions{}, control);
      for (float v : out.texels) ASSERT_EQ(v, 0.7123f) << "roughness " << r << " size " << size;
    }
  }
}

// A 0.5-degree sun of 1e6 centred on the cube corner (1, 1, 1) over a sky of 1: the corner
// texels of three faces share it. Near the sun the outputs are sun-dominated; away from it the
// sky must survive the sun's magnitude in the sums (compensated summation).
TEST(OpenClGgx, HalfDegreeSunOnCubeCorner) {
  NullJobControl control;
  const int n = 64;
  CubeMap cube(n);
  const glm::dvec3 sun = glm::normalize(glm::dvec3(1, 1, 1));
  const double cos_r = std::cos(0.25 * std::numbers::pi / 180.0);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        int inside = 0;
        constexpr int kSub = 32;
        if (glm::dot(TexelDirection(f, i, j, n), sun) > 0.99) {
          for (int sj = 0; sj < kSub; ++sj)
            for (int si = 0; si < kSub; ++si) {
              const glm::dvec3 s =
                  glm::normalize(FaceCoordsToVector(f, 2.0 * (i + (si + 0.5) / kSub) / n - 1.0,
                                                    2.0 * (j + (sj + 0.5) / kSub) / n - 1.0));
              inside += glm::dot(s, sun) >= cos_r;
            }
        }
        for (int c = 0; c < 3; ++c)
          cube.Texel(f, i, j)[c] = static_cast<float>(1.0 + 1e6 * inside / (kSub * kSub));
      }
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.1, 32}, {0.3, 16}, {0.7, 4}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    const ReferenceLobe lobe{ReferenceKernel::kGgx, 0.0, alpha};
    // Texels around the corner (sun-dominated) and everywhere else.
    std::vector<std::size_t> near, far;
    const std::vector<glm::dvec3> dirs = CubeDirections(size);
    for (std::size_t t = 0; t < dirs.size(); ++t)
      (glm::dot(dirs[t], sun) > 0.9 ? near : far).push_back(t);
    std::mt19937 rng(7);
    std::shuffle(far.begin(), far.end(), rng);
    far.resize(std::min<std::size_t>(far.size(), 64));
    const Error en = Compare(out, src, lobe, near), ef = Compare(out, src, lobe, far);
    EXPECT_LT(en.rel_rms, kProfileBound) << "near the sun, roughness " << r;
    EXPECT_LT(ef.rel_rms, kProfileBound) << "sky, roughness " << r;
  }
}

// One hot texel on an edge of +X (its top row, middle), zero elsewhere: outputs >= 0, finite,
// the brightest output points at it, and the reference is matched.
TEST(OpenClGgx, HotTexelOnEdge) {
  NullJobControl control;
  const int n = 32;
  CubeMap cube(n);
  cube.Texel(kPosX, n / 2, 0)[0] = 1e3f;
  cube.Texel(kPosX, n / 2, 0)[1] = 1e3f;
  cube.Texel(kPosX, n / 2, 0)[2] = 1e3f;
  const glm::dvec3 hot = TexelDirection(kPosX, n / 2, 0, n);
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.15, 16}, {0.4, 8}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    std::size_t best = 0;
    for (std::size_t t = 0; t < out.TexelCount(); ++t) {
      ASSERT_GE(out.texels[t * 3], 0.0f);
      if (out.texels[t * 3] > out.texels[best * 3]) best = t;
    }
    const std::vector<glm::dvec3> dirs = CubeDirections(size);
    EXPECT_GT(glm::dot(dirs[best], hot), std::cos(2.5 * 2.0 / size))
        << "argmax far from the hot texel";
    // Only texels that see the hot texel carry signal: compare where the reference is non-zero.
    const Error e =
        Compare(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(size, 1u << 20));
    EXPECT_LT(e.rel_rms, kProfileBound) << "roughness " << r;
  }
}

// Texel-scale checkerboard (0 and 2 on alternate source texels): every lobe wider than a texel
// averages it; the sums over pyramid nodes see the exact node means.
TEST(OpenClGgx, TexelCheckerboard) {
  NullJobControl control;
  const int n = 64;
  CubeMap cube(n);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) cube.Texel(f, i, j)[c] = ((i + j + f) % 2) ? 2.0f : 0.0f;
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.1, 32}, {0.3, 16}, {0.8, 4}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    const Error e =
        Compare(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(size, 96));
    EXPECT_LT(e.rel_rms, kProfileBound) << "roughness " << r;
  }
}

// 1x1 and 2x2 levels of a rough lobe on a probe, every texel compared.
TEST(OpenClGgx, TinyLevels) {
  NullJobControl control;
  for (auto& [name, cube] : TestProbes(32)) {
    const SourceTexels src = MakeSourceTexels(cube);
    opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
    for (int size : {1, 2}) {
      for (double r : {0.3, 1.0}) {
        const CubeMap out =
            opencl::GgxGather(device, r * r, size, opencl::GgxPlanOptions{}, control);
        const Error e =
            Compare(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, r * r}, Texels(size, 64));
        EXPECT_LT(e.rel_rms, kProfileBound) << name << " size " << size << " roughness " << r;
      }
    }
  }
}

// Results do not depend on the number of threads that built the plan (fixed chunking).
TEST(OpenClGgx, DeterministicAcrossThreadCounts) {
  NullJobControl control;
  auto probes = TestProbes(32);
  const CubeMap& cube = probes.front().second;
  Executor one(1);
  opencl::DeviceSource a(TestRuntime(), cube, one, 0);
  opencl::DeviceSource b(TestRuntime(), cube, TestExecutor(), 0);
  const CubeMap x = opencl::GgxGather(a, 0.09, 16, opencl::GgxPlanOptions{}, control);
  const CubeMap y = opencl::GgxGather(b, 0.09, 16, opencl::GgxPlanOptions{}, control);
  EXPECT_EQ(x.texels, y.texels);
}

}  // namespace
}  // namespace probebake::engine
