#include "engine/hierarchy/gather_plan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>

#include "engine/base/errors.h"

namespace probebake::engine::opencl {

namespace {

constexpr double kPi = std::numbers::pi;
// Margin added to every bounding-cap radius so that float rounding of centres and dot products
// never makes a cap too small (a wider cap only refines more).
constexpr double kCapMargin = 1e-5;

// Exact sums over one node's source texels.
struct Moments {
  double w = 0, s[3] = {0, 0, 0}, sy = 0;
  double g[3] = {0, 0, 0}, m[3] = {0, 0, 0};
  double mc[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};  // smallest texel radiance
  void Add(const Moments& o) {
    w += o.w;
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], o.lo[c]);
    sy += o.sy;
    for (int c = 0; c < 3; ++c) {
      s[c] += o.s[c];
      g[c] += o.g[c];
      m[c] += o.m[c];
    }
    for (int c = 0; c < 9; ++c) mc[c] += o.mc[c];
  }
};

// Rec. 709 luminance: the weight of the radiance centroid.
double Luminance(const float* t) { return 0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2]; }

Moments TexelMoments(const CubeMap& cube, const std::vector<double>& omega, int f, int i, int j) {
  Moments mo;
  const glm::dvec3 d = TexelDirection(f, i, j, cube.size);
  const double w = omega[static_cast<std::size_t>(j) * cube.size + i];
  const float* t = cube.Texel(f, i, j);
  const double y = Luminance(t);
  mo.w = w;
  mo.sy = w * y;
  for (int c = 0; c < 3; ++c) {
    mo.s[c] = w * t[c];
    mo.lo[c] = t[c];
    mo.g[c] = w * d[c];
    mo.m[c] = w * y * d[c];
    for (int a = 0; a < 3; ++a) mo.mc[3 * c + a] = w * t[c] * d[a];
  }
  return mo;
}

void Pack(const Moments& mo, float* ggx, float* cos16) {
  const double glen = std::sqrt(mo.g[0] * mo.g[0] + mo.g[1] * mo.g[1] + mo.g[2] * mo.g[2]);
  const double var_g = std::max(0.0, 2.0 * (1.0 - glen / mo.w));
  double lum[3] = {mo.g[0] / glen, mo.g[1] / glen, mo.g[2] / glen};
  double var_l = var_g;
  const double mlen = std::sqrt(mo.m[0] * mo.m[0] + mo.m[1] * mo.m[1] + mo.m[2] * mo.m[2]);
  if (mo.sy > 0.0 && mlen > 0.0) {
    for (int c = 0; c < 3; ++c) lum[c] = mo.m[c] / mlen;
    var_l = std::max(0.0, 2.0 * (1.0 - mlen / mo.sy));
  }
  const double lbar[3] = {mo.s[0] / mo.w, mo.s[1] / mo.w, mo.s[2] / mo.w};
  for (int c = 0; c < 3; ++c) {
    ggx[c] = static_cast<float>(mo.g[c] / glen);
    ggx[4 + c] = static_cast<float>(lum[c]);
    ggx[9 + c] = static_cast<float>(lbar[c]);
  }
  ggx[3] = static_cast<float>(var_g / 4.0);
  ggx[7] = static_cast<float>(var_l / 4.0);
  ggx[8] = static_cast<float>(mo.w);
  if (cos16) {
    for (int c = 0; c < 3; ++c) cos16[c] = static_cast<float>(mo.g[c]);
    cos16[3] = static_cast<float>(mo.w);
    for (int ch = 0; ch < 3; ++ch) {
      for (int a = 0; a < 3; ++a) {
        cos16[4 + 4 * ch + a] = static_cast<float>(mo.mc[3 * ch + a] - lbar[ch] * mo.g[a]);
      }
      cos16[7 + 4 * ch] = static_cast<float>(lbar[ch]);
    }
  }
}

glm::dvec3 CornerDirection(int f, int i, int j, int size) {
  return glm::normalize(FaceCoordsToVector(f, 2.0 * i / size - 1.0, 2.0 * j / size - 1.0));
}

double Angle(const glm::dvec3& a, const glm::dvec3& b) {
  return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0));
}

}  // namespace

namespace {

// The error model's constants (gather_plan.h GgxPlanForTolerance): the largest ratio of measured
// to modelled error over the bundled probes (face 256, the bench's GGX chain, 256 texels against
// the float64 reference, docs/opencl.md "Error budget"), rounded up. C_near grows as sqrt(alpha)
// over the chain (0.058, 0.044, 0.045, 0.052 times sqrt(alpha) at roughness 0.553, 0.368, 0.225,
// 0.106): C_near = 0.07 sqrt(alpha). C_far 6.4e-3 at roughness 0.225; C_horizon 0.1 (studio,
// irradiance 16 and 32).
constexpr double kNearConstant = 0.07;
constexpr double kFarConstant = 8e-3;
constexpr double kHorizonConstant = 0.12;
// The opening's range: below 0.5 a node's own cap reaches the tile; beyond 8 the far term is
// under 1e-5 and the plan near the reference's cost.
constexpr double kMinOpening = 0.5, kMaxOpening = 8.0;

// Face sizes of the pyramid levels of a source of face `n` (as BuildMomentPyramid).
std::vector<int> LevelSizes(int n) {
  std::vector<int> sizes;
  for (int s = n;; s /= 2) {
    sizes.push_back(s);
    if (s % 2 != 0 || s == 1) break;
  }
  return sizes;
}

}  // namespace

GgxBudgetPlan GgxPlanForTolerance(double tolerance, double alpha, int source_size) {
  GgxBudgetPlan plan;
  // The walk from face 8, not 16: at every budget it costs the same error (the coarse nodes are
  // used only far from the tile) and far fewer terms (a face-16 start emits ~770 nodes per tile
  // before any refinement); from face 4 a node straddling a horizon is too wide for the Taylor
  // sum and single texels near bright lights go wrong (bench, docs/opencl.md).
  plan.options.start_face = 8;
  const std::vector<int> sizes = LevelSizes(source_size);
  const auto near = [&](int k) {
    const double h = 2.0 / sizes[k];
    return k == 0 ? 0.0
                  : kNearConstant * std::sqrt(alpha) * (h / (2.0 * alpha)) * (h / (2.0 * alpha));
  };
  // Nodes straddling a horizon (where BuildGgxPlan refines them): the clamped kernel's kink, as
  // for irradiance, C_horizon (2 / F)^2 times the kernel's relative slope there, at most a
  // quarter of the budget.
  const double slope = 2.0 * alpha * alpha / (1.0 + alpha * alpha);
  double horizon = 0.0;
  if (slope * slope > plan.options.horizon_weight) {
    int f = 16;
    const auto model = [&](int face) {
      return kHorizonConstant * slope * (2.0 / face) * (2.0 / face);
    };
    while (f < source_size && model(f) > 0.25 * tolerance) f *= 2;
    plan.options.horizon_face = std::min(f, source_size);
    horizon = f >= source_size ? 0.0 : model(f);
  }
  int m0 = 0;
  while (m0 + 1 < static_cast<int>(sizes.size()) && near(m0 + 1) <= 0.75 * (tolerance - horizon)) {
    ++m0;
  }
  // BuildGgxPlan takes the largest k whose texel size is <= finest * 2 alpha: this m0 exactly.
  plan.options.finest = (2.0 / sizes[m0]) / (2.0 * alpha) * (1.0 + 1e-9);
  plan.finest_level = m0;
  const double far_budget = tolerance - horizon - near(m0);
  const double s = std::sqrt(kFarConstant / far_budget);
  plan.options.opening = std::clamp((s - 1.0) / 2.0, kMinOpening, kMaxOpening);
  const double s_used = 1.0 + 2.0 * plan.options.opening;
  plan.predicted = horizon + near(m0) + kFarConstant / (s_used * s_used);
  return plan;
}

IrradianceBudgetPlan IrradiancePlanForTolerance(double tolerance, int source_size) {
  IrradianceBudgetPlan plan;
  // The coarsest power-of-two terminator face T with C (2 / T)^2 <= tolerance, at most the
  // source's face (whose texels are exact).
  int t = 4;
  const auto model = [](int face) { return kHorizonConstant * (2.0 / face) * (2.0 / face); };
  while (t < source_size && model(t) > tolerance) t *= 2;
  t = std::min(t, source_size);
  plan.options.terminator_face = t;
  plan.predicted = t >= source_size ? 0.0 : model(t);
  return plan;
}

int MomentPyramid::LevelForFace(int face) const {
  for (int k = 0; k < levels(); ++k) {
    if (sizes[k] <= face) return k;
  }
  return levels() - 1;
}

MomentPyramid BuildMomentPyramid(const CubeMap& source, int cosine_face, Executor& executor) {
  MomentPyramid p;
  p.source_size = source.size;
  for (int s = source.size;; s /= 2) {
    p.sizes.push_back(s);
    if (s % 2 != 0 || s == 1) break;
  }
  p.offset.push_back(0);
  for (int s : p.sizes) p.offset.push_back(p.offset.back() + std::size_t{6} * s * s);
  p.node_first = p.levels() > 1 ? 1 : 0;
  const std::size_t packed = p.offset.back() - p.offset[p.node_first];
  p.ggx.resize(packed * 12);
  if (cosine_face > 0) {
    p.cosine_first = p.LevelForFace(cosine_face);
    p.cosine.resize((p.offset.back() - p.offset[p.cosine_first]) * 16);
  }
  p.min_radiance.resize(packed * 3);
  p.centre.resize(p.offset.back() * 3);
  p.source = &source;
  const std::vector<double> omega = FaceSolidAngles(source.size);

  HostVector<Moments> prev, cur;
  for (int k = 0; k < p.levels(); ++k) {
    const int s = p.sizes[k];
    const bool keep = k >= 1 && k + 1 < p.levels();  // the next level sums these
    cur.resize(keep ? std::size_t{6} * s * s : 0);
    // One chunk per face row keeps the work deterministic and parallel.
    executor.ParallelFor(std::size_t{6} * s, 8, [&](std::size_t lo, std::size_t hi) {
      for (std::size_t row = lo; row < hi; ++row) {
        const int f = static_cast<int>(row / s), j = static_cast<int>(row % s);
        for (int i = 0; i < s; ++i) {
          const std::size_t idx = p.Index(k, f, i, j);
          const bool pack_ggx = k >= p.node_first;
          const bool pack_cosine = p.has_cosine() && k >= p.cosine_first;
          if (k == 0) {
            const glm::dvec3 d = TexelDirection(f, i, j, s);
            for (int c = 0; c < 3; ++c) p.centre[idx * 3 + c] = static_cast<float>(d[c]);
            if (!pack_ggx && !pack_cosine) continue;
          }
          Moments mo;
          if (k == 0) {
            mo = TexelMoments(source, omega, f, i, j);
          } else {
            const int ps = p.sizes[k - 1];
            for (int dj = 0; dj < 2; ++dj) {
              for (int di = 0; di < 2; ++di) {
                const int ci = 2 * i + di, cj = 2 * j + dj;
                mo.Add(k == 1 ? TexelMoments(source, omega, f, ci, cj)
                              : prev[(static_cast<std::size_t>(f) * ps + cj) * ps + ci]);
              }
            }
          }
          if (keep) cur[(static_cast<std::size_t>(f) * s + j) * s + i] = mo;
          float ggx[12];
          Pack(mo, ggx, pack_cosine ? &p.cosine[(idx - p.offset[p.cosine_first]) * 16] : nullptr);
          if (pack_ggx) {
            const std::size_t pk = idx - p.offset[p.node_first];
            std::copy(ggx, ggx + 12, &p.ggx[pk * 12]);
            for (int c = 0; c < 3; ++c) p.min_radiance[pk * 3 + c] = mo.lo[c];
          }
          if (k > 0) {
            for (int c = 0; c < 3; ++c) p.centre[idx * 3 + c] = ggx[c];
          }
        }
      }
    });
    prev.swap(cur);
  }
  // Bounding-cap radii, computed on face 0 (every face is a rotation of it): the largest angle
  // from a node's centre to its four corners.
  p.radius.resize(p.levels());
  p.min_radius.resize(p.levels());
  for (int k = 0; k < p.levels(); ++k) {
    const int s = p.sizes[k];
    std::vector<glm::dvec3> corners(static_cast<std::size_t>(s + 1) * (s + 1));
    for (int j = 0; j <= s; ++j)
      for (int i = 0; i <= s; ++i)
        corners[static_cast<std::size_t>(j) * (s + 1) + i] = CornerDirection(0, i, j, s);
    std::vector<float>& rad = p.radius[k];
    rad.resize(static_cast<std::size_t>(s) * s);
    float lo = std::numeric_limits<float>::infinity();
    for (int j = 0; j < s; ++j) {
      for (int i = 0; i < s; ++i) {
        const float* c = &p.centre[p.Index(k, 0, i, j) * 3];
        const glm::dvec3 centre = glm::normalize(glm::dvec3(c[0], c[1], c[2]));
        double lowest = 1.0;
        for (int dj = 0; dj < 2; ++dj)
          for (int di = 0; di < 2; ++di)
            lowest = std::min(
                lowest,
                glm::dot(centre, corners[static_cast<std::size_t>(j + dj) * (s + 1) + i + di]));
        const float r = static_cast<float>(std::acos(std::clamp(lowest, -1.0, 1.0)) + kCapMargin);
        rad[static_cast<std::size_t>(j) * s + i] = r;
        lo = std::min(lo, r);
      }
    }
    p.min_radius[k] = lo;
  }
  return p;
}

bool TileSet::Lane(std::size_t t, int lane, int* f, int* i, int* j) const {
  if (i0[t] < 0) return false;  // direction tiles
  *f = face[t];
  *i = i0[t] + lane % kTileSide;
  *j = j0[t] + lane / kTileSide;
  return *i < size && *j < size;
}

TileSet MakeTileSet(int size, int group_side) {
  TileSet ts;
  ts.size = size;
  const int per_row = (size + kTileSide - 1) / kTileSide;
  const int g = std::max(1, group_side);
  const int groups_per_row = (per_row + g - 1) / g;
  const std::size_t tile_count = std::size_t{6} * per_row * per_row;
  ts.dirs.reserve(tile_count * 48);
  for (int f = 0; f < kFaceCount; ++f) {
    for (int gr = 0; gr < groups_per_row; ++gr) {
      for (int gc = 0; gc < groups_per_row; ++gc) {
        const auto group = static_cast<std::uint32_t>(ts.centre.size());
        glm::dvec3 sum(0.0);
        const int ti0 = gc * g, tj0 = gr * g;
        const int ti1 = std::min(per_row, ti0 + g), tj1 = std::min(per_row, tj0 + g);
        for (int tj = tj0; tj < tj1; ++tj) {
          for (int ti = ti0; ti < ti1; ++ti) {
            const std::size_t t = ts.face.size();
            ts.face.push_back(f);
            ts.i0.push_back(ti * kTileSide);
            ts.j0.push_back(tj * kTileSide);
            ts.group.push_back(group);
            ts.dirs.resize((t + 1) * 48);
            for (int lane = 0; lane < kTileLanes; ++lane) {
              const int i = std::min(ti * kTileSide + lane % kTileSide, size - 1);
              const int j = std::min(tj * kTileSide + lane / kTileSide, size - 1);
              const glm::dvec3 d = TexelDirection(f, i, j, size);
              sum += d;
              for (int c = 0; c < 3; ++c)
                ts.dirs[t * 48 + c * 16 + lane] = static_cast<float>(d[c]);
            }
          }
        }
        // Cap: the mean direction and the largest angle to a corner of the group's face region
        // (a convex spherical quadrilateral, farthest from any interior point at a corner).
        const glm::dvec3 centre = glm::normalize(sum);
        const int i0 = ti0 * kTileSide, j0 = tj0 * kTileSide;
        const int i1 = std::min(size, ti1 * kTileSide), j1 = std::min(size, tj1 * kTileSide);
        double r = 0.0;
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 2; ++b)
            r = std::max(r, Angle(centre, CornerDirection(f, a ? i1 : i0, b ? j1 : j0, size)));
        ts.centre.push_back(centre);
        ts.radius.push_back(r + kCapMargin);
      }
    }
  }
  return ts;
}

TileSet MakeDirectionTiles(const std::vector<glm::dvec3>& dirs) {
  TileSet ts;
  const std::size_t count = (dirs.size() + kTileLanes - 1) / kTileLanes;
  ts.dirs.resize(count * 48);
  ts.centre.resize(count);
  ts.radius.resize(count);
  ts.face.assign(count, 0);
  ts.i0.assign(count, -1);
  ts.j0.assign(count, -1);
  ts.group.resize(count);
  for (std::size_t t = 0; t < count; ++t) {
    ts.group[t] = static_cast<std::uint32_t>(t);
    glm::dvec3 sum(0.0);
    std::array<glm::dvec3, kTileLanes> lane_dirs;
    for (int lane = 0; lane < kTileLanes; ++lane) {
      const std::size_t k = std::min(dirs.size() - 1, t * kTileLanes + lane);
      lane_dirs[lane] = glm::normalize(dirs[k]);
      sum += lane_dirs[lane];
      for (int c = 0; c < 3; ++c)
        ts.dirs[t * 48 + c * 16 + lane] = static_cast<float>(lane_dirs[lane][c]);
    }
    // A cap around the mean direction; for directions spread over more than a hemisphere, the
    // whole sphere (the walk then refines everything to its finest level, which is always safe).
    const double len = glm::length(sum);
    const glm::dvec3 centre = len > 1e-9 ? sum / len : glm::dvec3(0, 0, 1);
    double r = 0.0;
    for (const glm::dvec3& d : lane_dirs) r = std::max(r, Angle(centre, d));
    ts.centre[t] = centre;
    ts.radius[t] = std::min(kPi, r + kCapMargin);
  }
  return ts;
}

namespace {

struct WalkNode {
  int k, f, i, j;
};

// One tile's output lists, grown by the walks.
struct TileLists {
  std::vector<std::uint32_t> texels, nodes;  // 2 per entry
  std::size_t terms = 0, texel_terms = 0;
  float lref[3];
  std::vector<WalkNode> stack;
};

void Emit(std::vector<std::uint32_t>& out, std::size_t base, int width, int stride) {
  out.push_back(static_cast<std::uint32_t>(base));
  out.push_back(static_cast<std::uint32_t>(width) << 16 | static_cast<std::uint32_t>(stride));
}

// Runs `walk(group, lists)` for every group of `tiles` in fixed chunks, concatenates the lists in
// group order (deterministic whatever the thread count) and gives every tile its group's range.
template <typename Walk>
void BuildLists(const TileSet& tiles, Executor& executor, GatherPlan& plan, const Walk& walk) {
  const std::size_t group_count = tiles.groups();
  constexpr std::size_t kChunk = 16;
  const std::size_t chunks = (group_count + kChunk - 1) / kChunk;
  struct Part {
    std::vector<std::uint32_t> list;
    std::vector<std::uint32_t> sizes;  // 2 per group: texel entries, node entries
  };
  std::vector<Part> parts(chunks);
  std::vector<float> lref(group_count * 4, 0.0f);
  std::vector<std::size_t> group_terms(group_count, 0), group_texel_terms(group_count, 0);
  executor.ParallelFor(chunks, 1, [&](std::size_t lo, std::size_t hi) {
    TileLists lists;
    for (std::size_t ch = lo; ch < hi; ++ch) {
      Part& part = parts[ch];
      for (std::size_t g = ch * kChunk; g < std::min(group_count, (ch + 1) * kChunk); ++g) {
        lists.texels.clear();
        lists.nodes.clear();
        lists.terms = 0;
        lists.texel_terms = 0;
        for (float& v : lists.lref) v = std::numeric_limits<float>::infinity();
        walk(g, lists);
        for (int c = 0; c < 3; ++c) {
          lref[g * 4 + c] =
              lists.lref[c] < std::numeric_limits<float>::infinity() ? lists.lref[c] : 0.0f;
        }
        if (part.list.capacity() == 0) {
          part.list.reserve((lists.texels.size() + lists.nodes.size()) * kChunk * 5 / 4);
        }
        part.list.insert(part.list.end(), lists.texels.begin(), lists.texels.end());
        part.list.insert(part.list.end(), lists.nodes.begin(), lists.nodes.end());
        part.sizes.push_back(static_cast<std::uint32_t>(lists.texels.size() / 2));
        part.sizes.push_back(static_cast<std::uint32_t>(lists.nodes.size() / 2));
        group_terms[g] = lists.terms;
        group_texel_terms[g] = lists.texel_terms;
      }
    }
  });
  // Concatenate in group order: within a part, groups follow each other as [texels, nodes].
  std::vector<std::uint32_t> group_ranges;
  group_ranges.reserve(group_count * 3);
  std::size_t at = 0;
  for (const Part& part : parts) {
    for (std::size_t k = 0; k < part.sizes.size(); k += 2) {
      const auto begin = static_cast<std::uint32_t>(at);
      const std::uint32_t middle = begin + part.sizes[k];
      const std::uint32_t end = middle + part.sizes[k + 1];
      group_ranges.insert(group_ranges.end(), {begin, middle, end});
      at = end;
    }
  }
  if (at > std::numeric_limits<std::uint32_t>::max()) {
    throw EngineError(ErrorCode::kLimitExceeded,
                      "hierarchical profile: " + std::to_string(at) +
                          " list entries for one output exceed the 32-bit list index (bake a "
                          "smaller face size)");
  }
  plan.list.reserve(at * 2);
  for (const Part& part : parts)
    plan.list.insert(plan.list.end(), part.list.begin(), part.list.end());
  plan.ranges.resize(tiles.count() * 4);
  plan.lref.resize(tiles.count() * 4);
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    const std::uint32_t g = tiles.group[t];
    plan.ranges[t * 4] = group_ranges[g * 3];
    plan.ranges[t * 4 + 1] = group_ranges[g * 3 + 1];
    plan.ranges[t * 4 + 2] = group_ranges[g * 3 + 2];
    plan.ranges[t * 4 + 3] = 0;
    for (int c = 0; c < 4; ++c) plan.lref[t * 4 + c] = lref[g * 4 + c];
  }
  // Terms per output lane, counted once for every tile that sums them.
  plan.terms = plan.texel_terms = 0;
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    plan.terms += group_terms[tiles.group[t]];
    plan.texel_terms += group_texel_terms[tiles.group[t]];
  }
}

struct Trig {
  std::vector<float> c, s;  // cos, sin of the per-(i, j) angle
  std::vector<float> a;     // the angle
};

Trig MakeTrig(const std::vector<float>& radius, double scale) {
  Trig t;
  t.c.resize(radius.size());
  t.s.resize(radius.size());
  t.a.resize(radius.size());
  for (std::size_t n = 0; n < radius.size(); ++n) {
    const double a = radius[n] * scale;
    t.a[n] = static_cast<float>(a);
    t.c[n] = static_cast<float>(std::cos(a));
    t.s[n] = static_cast<float>(std::sin(a));
  }
  return t;
}

// The tile's bounding cap in the form the walks test against.
struct Cap {
  float x, y, z;  // centre
  double t;       // radius
  float ct, st;   // cos t, sin t
};

Cap MakeCap(const TileSet& tiles, std::size_t t) {
  const glm::dvec3& c = tiles.centre[t];
  return {static_cast<float>(c.x),
          static_cast<float>(c.y),
          static_cast<float>(c.z),
          tiles.radius[t],
          static_cast<float>(std::cos(tiles.radius[t])),
          static_cast<float>(std::sin(tiles.radius[t]))};
}

void PushStart(const MomentPyramid& p, int start, std::vector<WalkNode>& stack) {
  const int ss = p.sizes[start];
  for (int f = kFaceCount - 1; f >= 0; --f)
    for (int j = ss - 1; j >= 0; --j)
      for (int i = ss - 1; i >= 0; --i) stack.push_back({start, f, i, j});
}

}  // namespace

GatherPlan BuildGgxPlan(const MomentPyramid& p, const TileSet& tiles, double alpha,
                        const GgxPlanOptions& options, Executor& executor) {
  GatherPlan plan;
  const int top = p.levels() - 1;
  int m0 = 0;
  while (m0 < top && 2.0 / p.sizes[m0 + 1] <= options.finest * 2.0 * alpha) ++m0;
  const int start = std::max(m0, p.LevelForFace(options.start_face));
  plan.finest_level = m0;
  const double spread = 1.0 + 2.0 * options.opening;
  std::vector<Trig> near(p.levels()), open(p.levels());
  for (int k = 0; k <= start; ++k) {
    near[k] = MakeTrig(p.radius[k], 1.0);
    if (k > m0) open[k] = MakeTrig(p.radius[k], spread);
  }
  const double slope = 2.0 * alpha * alpha / (1.0 + alpha * alpha);
  const int mh = slope * slope > options.horizon_weight ? p.LevelForFace(options.horizon_face)
                                                        : p.levels();  // no horizon refinement
  // Below a node whose cap lies within this angle of the tile's (plus the tile radius) every
  // node down to level m0 + 1 fails the open test: the node is refined completely, one block.
  const double full = m0 < top ? p.min_radius[m0 + 1] * spread : 0.0;

  BuildLists(tiles, executor, plan, [&](std::size_t g, TileLists& out) {
    const Cap cap = MakeCap(tiles, g);
    const float cf = static_cast<float>(std::cos(cap.t + full)),
                sf = static_cast<float>(std::sin(cap.t + full));
    const double cut = options.cutoff_angle;
    const float ccut = static_cast<float>(std::cos(cap.t + cut)),
                scut = static_cast<float>(std::sin(cap.t + cut));
    const auto take = [&](const float* l) {
      for (int c = 0; c < 3; ++c) out.lref[c] = std::min(out.lref[c], l[c]);
    };
    // 0 = drop, 1 = emit (a texel, a node at the finest level, or a node far enough to be used
    // whole), 2 = refine completely (one block at level m0), 3 = open.
    const auto decide = [&](const WalkNode& w, std::size_t n) {
      const std::size_t local = static_cast<std::size_t>(w.j) * p.sizes[w.k] + w.i;
      const float* c = &p.centre[n * 3];
      const float dot = cap.x * c[0] + cap.y * c[1] + cap.z * c[2];
      const Trig& nr = near[w.k];
      const float sin_sum = cap.st * nr.c[local] + cap.ct * nr.s[local];  // sin(t + rho)
      const bool small = cap.t + nr.a[local] < kPi / 2;
      // Wholly beyond every output's horizon: all reference weights are 0.
      if (small && dot <= -sin_sum) return 0;
      // Wholly beyond the cutoff of every output: theta > t + cutoff + rho.
      if (cut > 0.0 && cap.t + cut + nr.a[local] < kPi &&
          dot < ccut * nr.c[local] - scut * nr.s[local]) {
        return 0;
      }
      if (w.k > mh && !(small && dot >= sin_sum)) return 3;  // straddles a horizon
      if (w.k <= m0) return 1;
      const Trig& op = open[w.k];
      if (cap.t + op.a[local] < kPi && dot < cap.ct * op.c[local] - cap.st * op.s[local]) return 1;
      // Completely refined: theta + rho <= t + full (every descendant opens) and the node is
      // inside every output's hemisphere (no descendant is dropped).
      if (small && dot >= sin_sum && cap.t + full - nr.a[local] >= 0.0 &&
          dot >= cf * nr.c[local] + sf * nr.s[local]) {
        return 2;
      }
      return 3;
    };
    // Emits a width x width block of level k starting at node index n (k = 0: texels).
    const auto emit = [&](int k, std::size_t n, int width, const float* lower_bound) {
      if (k == 0) {
        Emit(out.texels, n, width, p.sizes[0]);
        out.texel_terms += static_cast<std::size_t>(width) * width;
      } else {
        Emit(out.nodes, n - p.offset[p.node_first], width, p.sizes[k]);
      }
      take(lower_bound);
      out.terms += static_cast<std::size_t>(width) * width;
    };
    const auto lbar = [&](int k, std::size_t n) {
      return k == 0 ? &p.source->texels[n * 3] : &p.ggx[(n - p.offset[p.node_first]) * 12 + 9];
    };
    std::vector<WalkNode>& stack = out.stack;
    stack.clear();
    PushStart(p, start, stack);
    while (!stack.empty()) {
      const WalkNode w = stack.back();
      stack.pop_back();
      const std::size_t n = p.Index(w.k, w.f, w.i, w.j);
      const int d = decide(w, n);
      if (d == 0) continue;
      if (d == 1) {
        emit(w.k, n, 1, lbar(w.k, n));
        continue;
      }
      const float* node_min = &p.min_radiance[(n - p.offset[p.node_first]) * 3];
      if (d == 2) {
        const int width = 1 << (w.k - m0);
        emit(m0, p.Index(m0, w.f, w.i * width, w.j * width), width, node_min);
        continue;
      }
      // Opened: when all four children are emitted as they are, as one 2x2 block.
      bool all = true;
      for (int dj = 0; dj < 2 && all; ++dj) {
        for (int di = 0; di < 2 && all; ++di) {
          const WalkNode ch{w.k - 1, w.f, 2 * w.i + di, 2 * w.j + dj};
          all = decide(ch, p.Index(ch.k, ch.f, ch.i, ch.j)) == 1;
        }
      }
      if (all) {
        emit(w.k - 1, p.Index(w.k - 1, w.f, 2 * w.i, 2 * w.j), 2, node_min);
        continue;
      }
      for (int dj = 1; dj >= 0; --dj)
        for (int di = 1; di >= 0; --di) stack.push_back({w.k - 1, w.f, 2 * w.i + di, 2 * w.j + dj});
    }
  });
  return plan;
}

GatherPlan BuildIrradiancePlan(const MomentPyramid& p, const TileSet& tiles,
                               const IrradiancePlanOptions& options, Executor& executor) {
  GatherPlan plan;
  if (!p.has_cosine()) {
    throw EngineError(ErrorCode::kInternal,
                      "BuildIrradiancePlan: pyramid without irradiance moments");
  }
  const int mh = std::max(p.cosine_first, p.LevelForFace(options.terminator_face));
  const int start = std::max(mh, p.LevelForFace(options.start_face));
  plan.finest_level = mh;
  std::vector<Trig> near(p.levels());
  for (int k = mh; k <= start; ++k) near[k] = MakeTrig(p.radius[k], 1.0);

  BuildLists(tiles, executor, plan, [&](std::size_t t, TileLists& out) {
    const Cap cap = MakeCap(tiles, t);
    std::vector<WalkNode>& stack = out.stack;
    stack.clear();
    PushStart(p, start, stack);
    // 0 = drop, 1 = emit, 2 = open.
    const auto decide = [&](const WalkNode& w, std::size_t n) {
      const std::size_t local = static_cast<std::size_t>(w.j) * p.sizes[w.k] + w.i;
      const float* c = &p.centre[n * 3];
      const float dot = cap.x * c[0] + cap.y * c[1] + cap.z * c[2];
      const Trig& nr = near[w.k];
      const bool small = cap.t + nr.a[local] < kPi / 2;
      const float sin_sum = cap.st * nr.c[local] + cap.ct * nr.s[local];  // sin(t + rho)
      if (small && dot <= -sin_sum) return 0;                             // beyond every horizon
      if (w.k == mh || (small && dot >= sin_sum)) return 1;               // finest, or visible
      return 2;
    };
    const auto emit = [&](const WalkNode& w, std::size_t n, int width) {
      const std::size_t pk = n - p.offset[p.cosine_first];
      for (int r = 0; r < width; ++r) {
        for (int q = 0; q < width; ++q) {
          const float* l = &p.cosine[(pk + static_cast<std::size_t>(r) * p.sizes[w.k] + q) * 16];
          for (int ch = 0; ch < 3; ++ch) out.lref[ch] = std::min(out.lref[ch], l[7 + 4 * ch]);
        }
      }
      Emit(out.nodes, pk, width, p.sizes[w.k]);
      out.terms += static_cast<std::size_t>(width) * width;
    };
    while (!stack.empty()) {
      const WalkNode w = stack.back();
      stack.pop_back();
      const std::size_t n = p.Index(w.k, w.f, w.i, w.j);
      const int d = decide(w, n);
      if (d == 0) continue;
      if (d == 1) {
        emit(w, n, 1);
        continue;
      }
      // Opened: when all four children are emitted, as one 2x2 block.
      const WalkNode first{w.k - 1, w.f, 2 * w.i, 2 * w.j};
      bool all = true;
      for (int dj = 0; dj < 2 && all; ++dj)
        for (int di = 0; di < 2 && all; ++di) {
          const WalkNode ch{w.k - 1, w.f, 2 * w.i + di, 2 * w.j + dj};
          all = decide(ch, p.Index(ch.k, ch.f, ch.i, ch.j)) == 1;
        }
      if (all) {
        emit(first, p.Index(first.k, first.f, first.i, first.j), 2);
        continue;
      }
      for (int dj = 1; dj >= 0; --dj)
        for (int di = 1; di >= 0; --di) stack.push_back({w.k - 1, w.f, 2 * w.i + di, 2 * w.j + dj});
    }
  });
  return plan;
}

}  // namespace probebake::engine::opencl
