#include "engine/opencl/filters.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "engine/base/host_memory.h"
#include "engine/opencl/launch.h"

namespace probebake::engine::opencl {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Every tile kernel runs with this local size, so PoCL compiles one work-group function per kernel
// (once per process, and cached on disk): each new local size would cost a compilation.
constexpr std::size_t kLocalSize = 1;
// Target duration of one gather dispatch (RunTiles): the cancellation latency it adds.
constexpr double kDispatchSeconds = 0.2;
// Texels per SH work-item (a multiple of 8, the lanes of the kernel's float8).
constexpr std::uint32_t kShChunk = 2048;
// Smallest alpha^2 the float kernels use: below it every GGX lobe is far narrower than any texel,
// the weights of the nearest texels dominate the sum completely, and alpha^2 this small keeps
// 1 / den^2 <= 1e24 within float range.
constexpr double kMinAlpha2 = 1e-12;

}  // namespace

struct DeviceSource::Impl {
  Impl(Runtime& r, const CubeMap& c, Executor& e, int irr)
      : runtime(r), cube(c), executor(e), irradiance_face(irr), queue(r.NewQueue()) {}

  Runtime& runtime;
  const CubeMap& cube;
  Executor& executor;
  int irradiance_face;
  Queue queue;
  std::optional<MomentPyramid> pyramid;
  double pyramid_ms = 0.0;
  HostVector<float> texel_host;  // x, y, z, Omega, r, g, b, 0 per texel
  Buffer texels;
  float min_radiance[3] = {0, 0, 0};
  Buffer ggx_nodes;
  Buffer cosine_nodes;
  HostVector<float> sh_host[7];
  Buffer sh[7];

  // A read-only buffer over a host block that outlives it (no copy where the device allows).
  template <typename T>
  Buffer Input(const HostVector<T>& host) {
    if (host.empty()) return runtime.NewBuffer(CL_MEM_READ_ONLY, 0);
    return runtime.NewBuffer(CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR, host.size() * sizeof(T),
                             host.data());
  }

  cl_mem Texels() {
    if (texels) return texels.get();
    const std::size_t n = cube.TexelCount();
    HostVector<float>& host = texel_host;
    host.assign(n * 8, 0.0f);
    const std::vector<double> omega = FaceSolidAngles(cube.size);
    for (int c = 0; c < 3; ++c) min_radiance[c] = std::numeric_limits<float>::infinity();
    std::size_t t = 0;
    for (int f = 0; f < kFaceCount; ++f) {
      for (int j = 0; j < cube.size; ++j) {
        for (int i = 0; i < cube.size; ++i, ++t) {
          const glm::dvec3 d = TexelDirection(f, i, j, cube.size);
          float* o = &host[t * 8];
          o[0] = static_cast<float>(d.x);
          o[1] = static_cast<float>(d.y);
          o[2] = static_cast<float>(d.z);
          o[3] = static_cast<float>(omega[static_cast<std::size_t>(j) * cube.size + i]);
          for (int c = 0; c < 3; ++c) {
            o[4 + c] = cube.texels[t * 3 + c];
            min_radiance[c] = std::min(min_radiance[c], o[4 + c]);
          }
        }
      }
    }
    texels = Input(host);
    return texels.get();
  }

  const MomentPyramid& Pyramid() {
    if (!pyramid) {
      const auto t0 = Clock::now();
      pyramid = BuildMomentPyramid(cube, irradiance_face, executor);
      pyramid_ms = MsSince(t0);
    }
    return *pyramid;
  }

  cl_mem GgxNodes() {
    if (!ggx_nodes) {
      const MomentPyramid& p = Pyramid();
      ggx_nodes = Input(p.ggx);
    }
    return ggx_nodes.get();
  }

  cl_mem CosineNodes() {
    const MomentPyramid& p = Pyramid();
    if (!p.has_cosine()) {
      throw EngineError(ErrorCode::kInternal, "DeviceSource built without irradiance moments");
    }
    if (!cosine_nodes) {
      cosine_nodes = Input(p.cosine);
    }
    return cosine_nodes.get();
  }
};

DeviceSource::DeviceSource(Runtime& runtime, const CubeMap& source, Executor& executor,
                           int irradiance_face)
    : impl_(std::make_unique<Impl>(runtime, source, executor, irradiance_face)) {}
DeviceSource::~DeviceSource() = default;
const CubeMap& DeviceSource::cube() const { return impl_->cube; }
Runtime& DeviceSource::runtime() const { return impl_->runtime; }
Executor& DeviceSource::executor() const { return impl_->executor; }
const MomentPyramid& DeviceSource::Pyramid() { return impl_->Pyramid(); }
double DeviceSource::pyramid_ms() const { return impl_->pyramid_ms; }

namespace {

// Runs a tile kernel over `tile_count` work-items in batches (checking for cancellation between
// them) and reads back its 64 floats per tile. `set_args(kernel, first, count, out)` sets all of
// one batch's arguments: the kernel's own, then its first tile, the tile count and the output.
template <typename SetArgs>
HostVector<float> RunTiles(DeviceSource::Impl& s, const char* name, std::size_t tile_count,
                           JobControl* control, SetArgs&& set_args) {
  HostVector<float> host(tile_count * 64);
  Buffer out = s.runtime.NewBuffer(CL_MEM_WRITE_ONLY, host.size() * sizeof(float));
  KernelLaunch kernel(s.runtime, name);
  const auto count = static_cast<cl_uint>(tile_count);
  // Dispatches of about kDispatchSeconds each, so that a cancel waits at most about that long
  // whatever the job: the first batch is small and each next one is sized from the rate the
  // previous one ran at (growing at most fourfold). Tiles are independent: the split does not
  // change a value.
  std::size_t batch = std::min<std::size_t>(tile_count, 64);
  for (std::size_t begin = 0; begin < tile_count;) {
    if (control) control->Check();
    const std::size_t n = std::min(batch, tile_count - begin);
    const auto t0 = Clock::now();
    set_args(kernel, static_cast<cl_uint>(begin), count, out);
    kernel.Enqueue(s.queue, {n}, {}, {kLocalSize});
    Finish(s.queue, name);
    begin += n;
    if (control) control->Fraction(static_cast<double>(begin) / static_cast<double>(tile_count));
    const double seconds = std::max(1e-4, MsSince(t0) / 1e3);
    const double next = static_cast<double>(n) * kDispatchSeconds / seconds;
    batch = std::clamp<std::size_t>(static_cast<std::size_t>(next), 16, 4 * n);
  }
  ReadBuffer(s.queue, out, host.data(), host.size() * sizeof(float), name);
  return host;
}

// The source texel whose centre is closest to `dir` (largest cosine, as the reference's fallback):
// among the texels that contain `dir` and the points a texel away from it in the tangent plane,
// which covers the neighbours across a face edge.
const float* NearestTexel(const CubeMap& cube, const glm::dvec3& d) {
  const glm::dvec3 a = std::abs(d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(d, a)), v = glm::cross(d, u);
  const double h = 2.0 / cube.size;
  std::size_t best = 0;
  double best_c = -2.0;
  for (int du = -1; du <= 1; ++du) {
    for (int dv = -1; dv <= 1; ++dv) {
      const TexelAddress t = VectorToTexel(d + h * (double(du) * u + double(dv) * v), cube.size);
      const glm::dvec3 s = TexelDirection(t.face, t.i, t.j, cube.size);
      const double c = d.x * s.x + d.y * s.y + d.z * s.z;  // as the reference computes it
      const std::size_t index = cube.Index(t.face, t.i, t.j);
      // Ties go to the first texel in texel order, as in the reference's scan.
      if (c > best_c || (c == best_c && index < best)) {
        best_c = c;
        best = index;
      }
    }
  }
  return &cube.texels[best];
}

// out = lref + N / W per lane; the nearest source texel where W is 0 (a kernel narrower than the
// texel spacing can leave every weight at 0). A sum that is not finite is a bug, not a fallback.
std::array<double, 3> Resolve(const HostVector<float>& raw, const float* lref, std::size_t t,
                              int lane, const glm::dvec3& dir, const CubeMap& cube,
                              std::size_t* fallbacks, const char* kernel) {
  const float* o = &raw[t * 64];
  const double w = o[lane];
  std::array<double, 3> v{};
  bool finite = std::isfinite(w);
  for (int c = 0; c < 3; ++c) {
    v[c] = lref[c] + o[16 * (c + 1) + lane] / w;
    finite = finite && std::isfinite(o[16 * (c + 1) + lane]);
  }
  if (!finite || w < 0.0) {
    throw EngineError(ErrorCode::kInternal,
                      std::string("OpenCL kernel ") + kernel +
                          " produced a non-finite or negative sum (W = " + std::to_string(w) +
                          ") for output direction (" + std::to_string(dir.x) + ", " +
                          std::to_string(dir.y) + ", " + std::to_string(dir.z) + ")");
  }
  if (w == 0.0) {
    const float* t0 = NearestTexel(cube, dir);
    for (int c = 0; c < 3; ++c) v[c] = t0[c];
    ++*fallbacks;
  }
  return v;
}

CubeMap FinishCube(const HostVector<float>& raw, const HostVector<float>& lref,
                   const TileSet& tiles, const CubeMap& source, FilterStats* stats,
                   const char* kernel) {
  CubeMap out(tiles.size);
  std::size_t fallbacks = 0;
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (int lane = 0; lane < kTileLanes; ++lane) {
      int f, i, j;
      if (!tiles.Lane(t, lane, &f, &i, &j)) continue;
      const glm::dvec3 dir = TexelDirection(f, i, j, tiles.size);
      const auto v = Resolve(raw, &lref[t * 4], t, lane, dir, source, &fallbacks, kernel);
      float* o = out.Texel(f, i, j);
      for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(v[c]);
    }
  }
  if (stats) stats->fallbacks += fallbacks;
  return out;
}

}  // namespace

CubeMap GgxGather(DeviceSource& source, double alpha, int size, const GgxPlanOptions& options,
                  JobControl& control, FilterStats* stats) {
  DeviceSource::Impl& s = source.impl();
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  auto t0 = Clock::now();
  const MomentPyramid& p = s.Pyramid();
  const TileSet tiles = MakeTileSet(size, options.group_side);
  const GatherPlan plan = BuildGgxPlan(p, tiles, alpha, options, s.executor);
  st.plan_ms += MsSince(t0);
  st.tiles += tiles.count();
  st.pairs += plan.pairs();
  st.texel_pairs += plan.texel_terms * kTileLanes;
  st.finest_level = plan.finest_level;
  control.Check();

  t0 = Clock::now();
  const cl_mem texels = s.Texels();
  const cl_mem nodes = s.GgxNodes();
  Buffer list = s.Input(plan.list);
  Buffer ranges = s.Input(plan.ranges);
  Buffer dirs = s.Input(tiles.dirs);
  Buffer lref = s.Input(plan.lref);
  st.upload_ms += MsSince(t0);

  t0 = Clock::now();
  const float alpha2 = static_cast<float>(std::max(alpha * alpha, kMinAlpha2));
  const HostVector<float> raw =
      RunTiles(s, "ggx_gather", tiles.count(), &control,
               [&](KernelLaunch& k, cl_uint first, cl_uint count, const Buffer& out) {
                 k.Args(texels, nodes, list, ranges, dirs, lref, alpha2, first, count, out);
               });
  st.kernel_ms += MsSince(t0);

  t0 = Clock::now();
  CubeMap out = FinishCube(raw, plan.lref, tiles, s.cube, &st, "ggx_gather");
  st.finish_ms += MsSince(t0);
  return out;
}

std::vector<std::array<double, 3>> GatherTiles(DeviceSource& source, const char* kernel_name,
                                               float param, const TileSet& tiles,
                                               const GatherPlan& plan, JobControl& control,
                                               FilterStats* stats) {
  DeviceSource::Impl& s = source.impl();
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  st.tiles += tiles.count();
  st.pairs += plan.pairs();
  st.texel_pairs += plan.texel_terms * kTileLanes;
  st.finest_level = plan.finest_level;
  auto t0 = Clock::now();
  const cl_mem texels = s.Texels();
  const cl_mem nodes = s.GgxNodes();
  Buffer list = s.Input(plan.list);
  Buffer ranges = s.Input(plan.ranges);
  Buffer dirs = s.Input(tiles.dirs);
  Buffer lref = s.Input(plan.lref);
  st.upload_ms += MsSince(t0);
  t0 = Clock::now();
  const HostVector<float> raw =
      RunTiles(s, kernel_name, tiles.count(), &control,
               [&](KernelLaunch& k, cl_uint first, cl_uint count, const Buffer& out) {
                 k.Args(texels, nodes, list, ranges, dirs, lref, param, first, count, out);
               });
  st.kernel_ms += MsSince(t0);
  t0 = Clock::now();
  std::vector<std::array<double, 3>> out(tiles.count() * kTileLanes);
  std::size_t fallbacks = 0;
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (int lane = 0; lane < kTileLanes; ++lane) {
      const float* d = &tiles.dirs[t * 48 + lane];
      const glm::dvec3 dir = glm::normalize(glm::dvec3(d[0], d[16], d[32]));
      out[t * kTileLanes + lane] =
          Resolve(raw, &plan.lref[t * 4], t, lane, dir, s.cube, &fallbacks, kernel_name);
    }
  }
  st.fallbacks += fallbacks;
  st.finish_ms += MsSince(t0);
  return out;
}

CubeMap IrradianceGather(DeviceSource& source, int size, const IrradiancePlanOptions& options,
                         JobControl& control, FilterStats* stats) {
  DeviceSource::Impl& s = source.impl();
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  auto t0 = Clock::now();
  const MomentPyramid& p = s.Pyramid();
  if (!p.has_cosine() || p.cosine_first > p.LevelForFace(options.terminator_face)) {
    throw EngineError(ErrorCode::kInternal,
                      "IrradianceGather: the DeviceSource's irradiance moments do not reach face " +
                          std::to_string(options.terminator_face));
  }
  const TileSet tiles = MakeTileSet(size, options.group_side);
  const GatherPlan plan = BuildIrradiancePlan(p, tiles, options, s.executor);
  st.plan_ms += MsSince(t0);
  st.tiles += tiles.count();
  st.pairs += plan.pairs();
  st.finest_level = plan.finest_level;
  control.Check();

  t0 = Clock::now();
  const cl_mem nodes = s.CosineNodes();
  Buffer list = s.Input(plan.list);
  Buffer ranges = s.Input(plan.ranges);
  Buffer dirs = s.Input(tiles.dirs);
  Buffer lref = s.Input(plan.lref);
  st.upload_ms += MsSince(t0);

  t0 = Clock::now();
  const HostVector<float> raw =
      RunTiles(s, "irradiance_gather", tiles.count(), &control,
               [&](KernelLaunch& k, cl_uint first, cl_uint count, const Buffer& out) {
                 k.Args(nodes, list, ranges, dirs, lref, first, count, out);
               });
  st.kernel_ms += MsSince(t0);

  t0 = Clock::now();
  CubeMap out = FinishCube(raw, plan.lref, tiles, s.cube, &st, "irradiance_gather");
  st.finish_ms += MsSince(t0);
  return out;
}

namespace {

HostVector<float> RunBruteForce(DeviceSource::Impl& s, const ReferenceLobe& lobe,
                                const TileSet& tiles, HostVector<float>& lref,
                                JobControl* control) {
  const cl_mem texels = s.Texels();
  lref.assign(tiles.count() * 4, 0.0f);
  for (std::size_t t = 0; t < tiles.count(); ++t)
    for (int c = 0; c < 3; ++c) lref[t * 4 + c] = s.min_radiance[c];
  Buffer dirs = s.Input(tiles.dirs);
  Buffer lref_buf = s.Input(lref);
  const auto texel_count = static_cast<cl_uint>(s.cube.TexelCount());
  cl_int kind = 0;
  float param = 0.0f;
  switch (lobe.kernel) {
    case ReferenceKernel::kCosine:
      kind = 0;
      break;
    case ReferenceKernel::kGgx:
      kind = 1;
      param = static_cast<float>(std::max(lobe.alpha * lobe.alpha, kMinAlpha2));
      break;
    case ReferenceKernel::kPhong:
      kind = 2;
      param = static_cast<float>(lobe.exponent);
      break;
  }
  return RunTiles(s, "brute_force", tiles.count(), control,
                  [&](KernelLaunch& k, cl_uint first, cl_uint count, const Buffer& out) {
                    k.Args(texels, texel_count, dirs, lref_buf, kind, param, first, count, out);
                  });
}

}  // namespace

CubeMap BruteForceCube(DeviceSource& source, const ReferenceLobe& lobe, int size,
                       JobControl& control, FilterStats* stats) {
  DeviceSource::Impl& s = source.impl();
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  const TileSet tiles = MakeTileSet(size);
  st.tiles += tiles.count();
  st.pairs += tiles.count() * kTileLanes * s.cube.TexelCount();
  st.texel_pairs += tiles.count() * kTileLanes * s.cube.TexelCount();
  auto t0 = Clock::now();
  HostVector<float> lref;
  const HostVector<float> raw = RunBruteForce(s, lobe, tiles, lref, &control);
  st.kernel_ms += MsSince(t0);
  t0 = Clock::now();
  CubeMap out = FinishCube(raw, lref, tiles, s.cube, &st, "brute_force");
  st.finish_ms += MsSince(t0);
  return out;
}

std::vector<std::array<double, 3>> BruteForceAt(DeviceSource& source, const ReferenceLobe& lobe,
                                                const std::vector<glm::dvec3>& dirs) {
  if (dirs.empty()) return {};
  DeviceSource::Impl& s = source.impl();
  const TileSet tiles = MakeDirectionTiles(dirs);
  HostVector<float> lref;
  const HostVector<float> raw = RunBruteForce(s, lobe, tiles, lref, nullptr);
  std::vector<std::array<double, 3>> out(dirs.size());
  std::size_t fallbacks = 0;
  for (std::size_t n = 0; n < dirs.size(); ++n) {
    const std::size_t t = n / kTileLanes;
    const int lane = static_cast<int>(n % kTileLanes);
    out[n] = Resolve(raw, &lref[t * 4], t, lane, glm::normalize(dirs[n]), s.cube, &fallbacks,
                     "brute_force");
  }
  return out;
}

ShCoefficients ShProject(DeviceSource& source, int order) {
  if (order < 1 || order > kMaxShOrder) {
    throw EngineError(ErrorCode::kInvalidSpec, "sh.order: " + std::to_string(order) +
                                                   " is outside [1, " +
                                                   std::to_string(kMaxShOrder) + "]");
  }
  DeviceSource::Impl& s = source.impl();
  const std::size_t n = s.cube.TexelCount();
  const std::size_t items = (n + kShChunk - 1) / kShChunk;
  const std::size_t padded = items * kShChunk;
  if (!s.sh[0]) {
    HostVector<float>* soa = s.sh_host;
    for (int a = 0; a < 7; ++a) soa[a].assign(padded, 0.0f);
    const std::vector<double> omega = FaceSolidAngles(s.cube.size);
    std::size_t t = 0;
    for (int f = 0; f < kFaceCount; ++f) {
      for (int j = 0; j < s.cube.size; ++j) {
        for (int i = 0; i < s.cube.size; ++i, ++t) {
          const glm::dvec3 d = TexelDirection(f, i, j, s.cube.size);
          soa[0][t] = static_cast<float>(d.x);
          soa[1][t] = static_cast<float>(d.y);
          soa[2][t] = static_cast<float>(d.z);
          soa[3][t] = static_cast<float>(omega[static_cast<std::size_t>(j) * s.cube.size + i]);
          for (int c = 0; c < 3; ++c) soa[4 + c][t] = s.cube.texels[t * 3 + c];
        }
      }
    }
    for (int a = 0; a < 7; ++a) s.sh[a] = s.Input(soa[a]);
  }
  // f_lm = sqrt((2l+1)/(4 pi) (l-|m|)! / (l+|m|)!), times sqrt 2 for m != 0 (sh.cpp).
  const int count = ShCount(order);
  std::vector<float> factor(count);
  for (int l = 0; l < order; ++l) {
    for (int m = -l; m <= l; ++m) {
      const int am = m < 0 ? -m : m;
      double ratio = 1.0;
      for (int k = l - am + 1; k <= l + am; ++k) ratio /= k;
      double f = std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * ratio);
      if (m != 0) f *= std::numbers::sqrt2;
      factor[l * (l + 1) + m] = static_cast<float>(f);
    }
  }
  Buffer factor_buf = s.runtime.NewBuffer(CL_MEM_READ_ONLY, factor.size() * 4, factor.data());
  const std::size_t out_floats = items * count * 3 * 8;
  Buffer out = s.runtime.NewBuffer(CL_MEM_WRITE_ONLY, out_floats * 4);
  const cl_uint chunk = kShChunk;
  const cl_int ord = order;
  KernelLaunch(s.runtime, "sh_project")
      .Args(s.sh[0], s.sh[1], s.sh[2], s.sh[3], s.sh[4], s.sh[5], s.sh[6], chunk, ord, factor_buf,
            out)
      .Enqueue(s.queue, {items}, {}, {kLocalSize});
  std::vector<float> host(out_floats);
  ReadBuffer(s.queue, out, host.data(), host.size() * 4, "sh_project");
  ShCoefficients sh;
  sh.order = order;
  sh.c.assign(count, {0.0, 0.0, 0.0});
  for (std::size_t w = 0; w < items; ++w)
    for (int kk = 0; kk < count; ++kk)
      for (int c = 0; c < 3; ++c)
        for (int lane = 0; lane < 8; ++lane)
          sh.c[kk][c] += host[((w * count + kk) * 3 + c) * 8 + lane];
  return sh;
}

double WarmUp(Runtime& runtime, Executor& executor) {
  const auto t0 = Clock::now();
  CubeMap tiny(4);
  for (float& v : tiny.texels) v = 1.0f;
  NullJobControl control;
  DeviceSource source(runtime, tiny, executor);
  GgxGather(source, 0.25, 4, GgxPlanOptions{}, control);
  {
    // phong_gather (engine/opencl/phong_gather.h) takes the same plan and arguments.
    const TileSet tiles = MakeTileSet(4);
    const GatherPlan plan = BuildGgxPlan(source.Pyramid(), tiles, 0.25, GgxPlanOptions{}, executor);
    GatherTiles(source, "phong_gather", 4.0f, tiles, plan, control);
  }
  IrradianceGather(source, 4, IrradiancePlanOptions{}, control);
  BruteForceCube(source, ReferenceLobe{ReferenceKernel::kCosine}, 2, control);
  ShProject(source, 3);
  return MsSince(t0);
}

}  // namespace probebake::engine::opencl
