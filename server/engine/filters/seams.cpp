#include "engine/filters/seams.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <vector>

#include "engine/base/errors.h"
#include "engine/filters/edge_fixup.h"

namespace probebake::engine {

namespace {

std::array<double, 3> ChannelFloors(const CubeMap& level, double relative_floor) {
  std::array<double, 3> mean = {0.0, 0.0, 0.0};
  const std::size_t n = level.TexelCount();
  for (std::size_t t = 0; t < n; ++t)
    for (int c = 0; c < 3; ++c) mean[c] += level.texels[3 * t + c];
  std::array<double, 3> eps;
  for (int c = 0; c < 3; ++c)
    eps[c] = std::max(relative_floor * mean[c] / static_cast<double>(n), 1e-30);
  return eps;
}

double At(const CubeMap& level, const TexelAddress& t, int c) {
  return level.Texel(t.face, t.i, t.j)[c];
}

// A point on the edge (unit vector) at along-edge coordinate u of `side` of `face`, the unit
// tangent of the perpendicular great circle pointing into `face`, and the angle one texel
// perpendicular to the edge subtends there.
struct EdgeFrame {
  glm::dvec3 point;
  glm::dvec3 inward;
  double texel_angle;
};

EdgeFrame MakeEdgeFrame(int face, EdgeSide side, double u, int size) {
  auto at = [&](double along, double perp) {
    // perp = 1 on the border, < 1 inside the face.
    switch (side) {
      case EdgeSide::kTop:
        return FaceCoordsToVector(face, along, -perp);
      case EdgeSide::kBottom:
        return FaceCoordsToVector(face, along, perp);
      case EdgeSide::kLeft:
        return FaceCoordsToVector(face, -perp, along);
      case EdgeSide::kRight:
        return FaceCoordsToVector(face, perp, along);
    }
    return glm::dvec3(0.0);
  };
  EdgeFrame f;
  f.point = glm::normalize(at(u, 1.0));
  // The edge's great circle contains the border line; its normal is perpendicular to the point.
  const glm::dvec3 normal = glm::normalize(glm::cross(at(-1.0, 1.0), at(1.0, 1.0)));
  const glm::dvec3 axis = FaceCoordsToVector(face, 0.0, 0.0);
  f.inward = glm::dot(normal, axis) > 0.0 ? normal : -normal;
  // Angular distance of face point (perp, u) from the edge's plane (the plane x = z for the
  // border perp = 1 of the face z = 1): asin((1 - perp) / (sqrt 2 |(perp, u, 1)|)); its rate at
  // the border is 1 / (sqrt 2 sqrt(2 + u^2)) per unit of perp, and a texel is 2 / size units.
  f.texel_angle = (2.0 / size) / (std::sqrt(2.0) * std::sqrt(2.0 + u * u));
  return f;
}

}  // namespace

SeamMetrics MeasureSeams(const CubeMap& level, const SeamOptions& options) {
  const int s = level.size;
  if (s < 1) throw EngineError(ErrorCode::kInternal, "MeasureSeams: empty level");
  const std::array<double, 3> eps = ChannelFloors(level, options.relative_floor);
  const std::array<CubeEdge, 12> edges = BuildCubeEdges();
  SeamMetrics m;
  m.size = s;
  m.has_slope = s >= 2;
  double sq0 = 0.0, sq1 = 0.0;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    for (int k = 0; k < s; ++k) {
      const EdgeTexelPair p0 = PairAcrossEdge(edges[e], k, 0, s);
      for (int c = 0; c < 3; ++c) {
        const double a0 = At(level, p0.a, c), b0 = At(level, p0.b, c);
        const double scale = std::max(eps[c], 0.5 * (a0 + b0));
        const double j0 = std::abs(a0 - b0) / scale;
        m.edge_s0[e] = std::max(m.edge_s0[e], j0);
        sq0 += j0 * j0;
        if (m.has_slope) {
          const EdgeTexelPair p1 = PairAcrossEdge(edges[e], k, 1, s);
          const double a1 = At(level, p1.a, c), b1 = At(level, p1.b, c);
          const double j1 = std::abs((a0 - a1) - (b1 - b0)) / scale;
          m.edge_s1[e] = std::max(m.edge_s1[e], j1);
          sq1 += j1 * j1;
        }
      }
    }
    m.s0 = std::max(m.s0, m.edge_s0[e]);
    m.s1 = std::max(m.s1, m.edge_s1[e]);
  }
  const double count = 12.0 * 3.0 * s;
  m.s0_rms = std::sqrt(sq0 / count);
  m.s1_rms = std::sqrt(sq1 / count);
  return m;
}

std::array<double, 3> SampleCubeRuntime(const CubeMap& level, const glm::dvec3& d, EdgeFixup fixup,
                                        int newton_steps) {
  const FaceCoords fc = FixupLookupCoords(fixup, d, level.size, newton_steps);
  const int s = level.size;
  const double fx = std::clamp((fc.sc + 1.0) * 0.5 * s - 0.5, 0.0, s - 1.0);
  const double fy = std::clamp((fc.tc + 1.0) * 0.5 * s - 0.5, 0.0, s - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, s - 1), y1 = std::min(y0 + 1, s - 1);
  const double tx = fx - x0, ty = fy - y0;
  const float *a = level.Texel(fc.face, x0, y0), *b = level.Texel(fc.face, x1, y0),
              *c = level.Texel(fc.face, x0, y1), *e = level.Texel(fc.face, x1, y1);
  std::array<double, 3> out;
  for (int k = 0; k < 3; ++k) {
    const double top = a[k] + (static_cast<double>(b[k]) - a[k]) * tx;
    const double bot = c[k] + (static_cast<double>(e[k]) - c[k]) * tx;
    out[k] = top + (bot - top) * ty;
  }
  return out;
}

GroundTruthSeamError MeasureSeamsAgainstReference(const CubeMap& level, EdgeFixup lookup,
                                                  const ReferenceFunction& reference,
                                                  const GroundTruthSeamOptions& options,
                                                  Executor* executor) {
  const int s = level.size;
  if (s < 1 || options.samples_per_texel < 1 || options.along_stride < 1 ||
      !(options.path_texels > 0.0)) {
    throw EngineError(ErrorCode::kInternal, "MeasureSeamsAgainstReference: bad options");
  }
  const std::array<double, 3> eps = ChannelFloors(level, options.relative_floor);
  const std::array<CubeEdge, 12> edges = BuildCubeEdges();
  struct PathJob {
    std::size_t edge;
    int k;
  };
  std::vector<PathJob> jobs;
  for (std::size_t e = 0; e < edges.size(); ++e)
    for (int k = 0; k < s; k += options.along_stride) jobs.push_back({e, k});

  const int half =
      std::max(1, static_cast<int>(std::lround(options.path_texels * options.samples_per_texel)));
  struct Acc {
    double near_max = 0, near_sq = 0, int_max = 0, int_sq = 0;
    std::size_t near_n = 0, int_n = 0;
  };
  std::vector<Acc> acc(jobs.size());
  auto run = [&](std::size_t lo, std::size_t hi) {
    for (std::size_t jb = lo; jb < hi; ++jb) {
      const CubeEdge& edge = edges[jobs[jb].edge];
      const double u = 2.0 * (jobs[jb].k + 0.5) / s - 1.0;
      const EdgeFrame frame = MakeEdgeFrame(edge.face_a, edge.side_a, u, s);
      const double step = frame.texel_angle / options.samples_per_texel;
      Acc& a = acc[jb];
      for (int q = -half; q < half; ++q) {
        const double theta = (q + 0.5) * step;  // midpoints: never exactly on the edge
        const glm::dvec3 d = std::cos(theta) * frame.point + std::sin(theta) * frame.inward;
        const FaceCoords fc = VectorToFaceCoords(d);
        const double dist = (1.0 - std::max(std::abs(fc.sc), std::abs(fc.tc))) * 0.5 * s;
        if (dist > options.path_texels) continue;
        const std::array<double, 3> got = SampleCubeRuntime(level, d, lookup, options.newton_steps);
        const std::array<double, 3> ref = reference(d);
        double err = 0.0;
        for (int c = 0; c < 3; ++c)
          err = std::max(err, std::abs(got[c] - ref[c]) / std::max(eps[c], ref[c]));
        if (dist <= options.near_texels) {
          a.near_max = std::max(a.near_max, err);
          a.near_sq += err * err;
          ++a.near_n;
        } else {
          a.int_max = std::max(a.int_max, err);
          a.int_sq += err * err;
          ++a.int_n;
        }
      }
    }
  };
  if (executor != nullptr) {
    executor->ParallelFor(jobs.size(), 4, run);
  } else {
    run(0, jobs.size());
  }
  GroundTruthSeamError out;
  double near_sq = 0, int_sq = 0;
  for (const Acc& a : acc) {
    out.near_max = std::max(out.near_max, a.near_max);
    out.interior_max = std::max(out.interior_max, a.int_max);
    near_sq += a.near_sq;
    int_sq += a.int_sq;
    out.near_samples += a.near_n;
    out.interior_samples += a.int_n;
  }
  if (out.near_samples) out.near_rms = std::sqrt(near_sq / static_cast<double>(out.near_samples));
  if (out.interior_samples)
    out.interior_rms = std::sqrt(int_sq / static_cast<double>(out.interior_samples));
  return out;
}

}  // namespace probebake::engine
