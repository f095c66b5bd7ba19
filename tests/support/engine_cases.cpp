#include "support/engine_cases.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include <glm/geometric.hpp>

#include "engine/image/image.h"

namespace probebake::test_support {

namespace fs = std::filesystem;

std::vector<std::pair<std::string, engine::CubeMap>> BundledProbes(int face) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(PROBEBAKE_TEST_DATA), ec))
    if (e.path().extension() == ".exr" || e.path().extension() == ".hdr") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<std::pair<std::string, engine::CubeMap>> out;
  for (const fs::path& f : files) {
    engine::InputOptions io;
    io.face_size = face;
    engine::Probe p = engine::LoadProbe(engine::ReadFileBytes(f.string(), {}), io, {}, f.string());
    if (p.layout == engine::Layout::kLatLong)
      out.emplace_back(f.filename().string(), std::move(p.cube));
  }
  EXPECT_FALSE(out.empty()) << "no lat-long probe in " << PROBEBAKE_TEST_DATA;
  return out;
}

engine::CubeMap CornerSun(int n) {
  engine::CubeMap cube(n);
  const glm::dvec3 sun = glm::normalize(glm::dvec3(1, 1, 1));
  const double cos_r = std::cos(0.25 * std::numbers::pi / 180.0);
  constexpr int kSub = 32;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        int inside = 0;
        if (glm::dot(engine::TexelDirection(f, i, j, n), sun) > 0.99) {
          for (int sj = 0; sj < kSub; ++sj)
            for (int si = 0; si < kSub; ++si) {
              const glm::dvec3 d = glm::normalize(
                  engine::FaceCoordsToVector(f, 2.0 * (i + (si + 0.5) / kSub) / n - 1.0,
                                             2.0 * (j + (sj + 0.5) / kSub) / n - 1.0));
              inside += glm::dot(d, sun) >= cos_r;
            }
        }
        for (int c = 0; c < 3; ++c)
          cube.Texel(f, i, j)[c] = static_cast<float>(1.0 + 1e6 * inside / (kSub * kSub));
      }
  return cube;
}

bool AllFinite(const engine::CubeMap& cube) {
  return std::all_of(cube.texels.begin(), cube.texels.end(),
                     [](float v) { return std::isfinite(v); });
}

engine::Probe ProbeOfCube(engine::CubeMap cube) {
  engine::Probe probe;
  probe.width = cube.size;
  probe.height = 6 * cube.size;
  probe.cube = std::move(cube);
  probe.layout = engine::Layout::kCubeStack;
  probe.digest = "sha256:test";
  return probe;
}

std::vector<std::size_t> SampleTexels(int size, std::size_t count, unsigned seed) {
  const std::size_t n = std::size_t{6} * size * size;
  std::vector<std::size_t> t;
  if (n <= count) {
    for (std::size_t k = 0; k < n; ++k) t.push_back(k);
    return t;
  }
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> u(0, n - 1);
  for (std::size_t k = 0; k < count; ++k) t.push_back(u(rng));
  return t;
}

ReferenceError CompareToReference(const engine::CubeMap& out, const engine::SourceTexels& src,
                                  const engine::ReferenceLobe& lobe,
                                  const std::vector<std::size_t>& texels,
                                  const std::vector<glm::dvec3>& directions) {
  const std::vector<glm::dvec3> dirs =
      directions.empty() ? engine::CubeDirections(out.size) : directions;
  double e2 = 0, r2 = 0, worst = 0;
  for (std::size_t t : texels) {
    const auto ref = engine::ReferenceFilterAt(src, lobe, dirs[t]);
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
  return {r2 > 0 ? std::sqrt(e2 / r2) : 0.0, worst};
}

}  // namespace probebake::test_support
