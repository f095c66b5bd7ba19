// probebake_bench PROBE... [options]: bakes each probe at face size 256 with the default profiles
// (GGX mirror level + levels down to 8, irradiance 32, SH order 3) on OpenCL and prints, per level,
// wall time against relative RMS error, with two baselines on the same input in the same run:
//   - the float64 reference (engine/filters/reference.h), evaluated on a sample of output texels
//     (the full reference at 256 takes minutes) and extrapolated to the whole level for its time;
//   - Filament's cmgen (Debian libfilament-tools), fed our 256 cube as a cross, its levels read
//     back and compared with the same reference samples.
// Relative RMS = sqrt(sum (out - ref)^2 / sum ref^2) over the RGB of the sampled texels.
//
// Cold vs warm start: the bench re-runs itself with `--startup-only` twice on one fresh PoCL
// cache directory (first run: empty cache = cold; second: warm) and prints runtime creation,
// program build and first-launch times of both.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <glm/geometric.hpp>
#include <map>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/bake.h"
#include "phong_bench.h"

namespace {

using namespace probebake::engine;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Options {
  std::vector<std::string> probes;
  int face = 256;
  int min_size = 8;
  int runs = 5;
  std::size_t samples = 256;
  std::string cmgen = "/usr/bin/cmgen";
  std::vector<int> cmgen_samples = {256, 512, 1024, 2048, 4096};
  std::string cache_dir;
  unsigned threads = 0;
  bool startup_only = false;
  bool skip_startup = false;
  bool phong = false;                 // --phong: the Phong family table (phong_bench.h)
  std::vector<int> phong_faces = {32, 64};
  std::vector<double> budgets = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2};
  std::vector<int> face_sizes;  // --face-sizes: cost against face size
  bool brute_force = false;     // --brute-force: the brute_force profile too (~15 s a probe)
  std::string csv;              // --csv FILE: every row of the run
  bool bake_only = false;       // --bake-only: our bakes alone, no baselines (profiling)
  int phong_chain = 0;          // --phong-chain S: the Phong family's chain at source S
};

// cmgen's level roughness (Filament tools/cmgen, lodToPerceptualRoughness): level i of L has
// perceptual roughness r with lod = i / (L - 1) = log2-fit r (2 - r) / ... inverted:
// r = (2 - sqrt(4 - 4 lod)) / 2.
double CmgenRoughness(int level, int levels) {
  const double lod = static_cast<double>(level) / (levels - 1);
  if (lod == 0.0) return 0.0;
  return std::clamp((std::sqrt(4.0 - 4.0 * lod) - 2.0) / -2.0, 0.0, 1.0);
}

// Our cube as a horizontal cross (4S x 3S: +Y above +Z, then -X +Z +X -Z, -Y below), each face in
// our orientation; cmgen --no-mirror reads it back face for face (checked by CalibrateCmgen).
void WriteCross(const CubeMap& c, const std::string& path) {
  const int n = c.size;
  std::vector<float> img(std::size_t{12} * n * n * 3, 0.0f);
  const auto put = [&](int f, int cx, int cy) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k)
          img[((static_cast<std::size_t>(cy) * n + j) * 4 * n + cx * n + i) * 3 + k] =
              c.Texel(f, i, j)[k];
  };
  put(kPosY, 1, 0);
  put(kNegX, 0, 1);
  put(kPosZ, 1, 1);
  put(kPosX, 2, 1);
  put(kNegZ, 3, 1);
  put(kNegY, 1, 2);
  WriteExr(path, 4 * n, 3 * n, img, PixelType::kFloat);
}

const char* kCmgenFace[6] = {"px", "nx", "py", "ny", "pz", "nz"};

// Runs cmgen's roughness prefilter on `cube`; returns its levels in our layout (or none).
std::vector<CubeMap> RunCmgen(const Options& o, const CubeMap& cube, int min_size, int samples,
                              const fs::path& work, double* ms) {
  fs::create_directories(work);
  const std::string cross = (work / "probe.exr").string();
  WriteCross(cube, cross);
  const fs::path out = work / "ld";
  fs::remove_all(out);
  const std::string cmd = o.cmgen + " -q -s " + std::to_string(cube.size) + " -f exr --no-mirror" +
                          " --ibl-min-lod-size=" + std::to_string(min_size) +
                          " --ibl-samples=" + std::to_string(samples) +
                          " --ibl-ld=" + out.string() + " " + cross + " > /dev/null 2>&1";
  const auto t0 = Clock::now();
  const int rc = std::system(cmd.c_str());
  *ms = MsSince(t0);
  std::vector<CubeMap> levels;
  if (rc != 0) {
    std::printf("cmgen failed (exit %d): %s\n", rc, cmd.c_str());
    return levels;
  }
  for (int level = 0;; ++level) {
    const fs::path first = out / "probe" / ("m" + std::to_string(level) + "_px.exr");
    if (!fs::exists(first)) break;
    CubeMap c;
    for (int f = 0; f < 6; ++f) {
      const Image im = ReadImageFile(
          (out / "probe" / ("m" + std::to_string(level) + "_" + kCmgenFace[f] + ".exr")).string());
      if (f == 0) c = CubeMap(im.width);
      for (int j = 0; j < im.width; ++j)
        for (int i = 0; i < im.width; ++i)
          for (int k = 0; k < 3; ++k) c.Texel(f, i, j)[k] = im.Pixel(i, j)[k];
    }
    levels.push_back(std::move(c));
  }
  return levels;
}

// cmgen's face layout, measured instead of assumed: a cube whose radiance encodes its own
// direction goes through cmgen at roughness 0; every texel must come back at its own place.
bool CalibrateCmgen(const Options& o, const fs::path& work) {
  const int n = 16;
  CubeMap c(n);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = TexelDirection(f, i, j, n);
        for (int k = 0; k < 3; ++k) c.Texel(f, i, j)[k] = static_cast<float>(d[k] + 2.0);
      }
  double ms = 0;
  const auto levels = RunCmgen(o, c, n, 64, work / "calibration", &ms);
  if (levels.empty()) return false;
  int wrong = 0;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const float* t = levels[0].Texel(f, i, j);
        const glm::dvec3 d(t[0] - 2.0, t[1] - 2.0, t[2] - 2.0);
        const TexelAddress a = VectorToTexel(d, n);
        wrong += a.face != f || a.i != i || a.j != j;
      }
  std::printf("cmgen orientation check (--no-mirror, cross input): %d of %d texels misplaced%s\n",
              wrong, 6 * n * n, wrong ? "  -> cmgen results below are NOT comparable" : "");
  return wrong == 0;
}

struct Sample {
  std::vector<std::size_t> texels;
  std::vector<std::array<double, 3>> ref;
  double ms = 0;  // reference time for the sample
};

Sample ReferenceSample(const SourceTexels& src, const ReferenceLobe& lobe, int size,
                       std::size_t count, Executor& ex) {
  Sample s;
  const std::size_t n = std::size_t{6} * size * size;
  if (n <= count) {
    for (std::size_t t = 0; t < n; ++t) s.texels.push_back(t);
  } else {
    std::mt19937 rng(1000u + static_cast<unsigned>(size));
    std::uniform_int_distribution<std::size_t> u(0, n - 1);
    for (std::size_t k = 0; k < count; ++k) s.texels.push_back(u(rng));
  }
  const std::vector<glm::dvec3> dirs = CubeDirections(size);
  s.ref.resize(s.texels.size());
  const auto t0 = Clock::now();
  ex.ParallelFor(s.texels.size(), 4, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t k = lo; k < hi; ++k)
      s.ref[k] = ReferenceFilterAt(src, lobe, dirs[s.texels[k]]);
  });
  s.ms = MsSince(t0);
  return s;
}

double RelRms(const CubeMap& out, const Sample& s) {
  double e2 = 0, r2 = 0;
  for (std::size_t k = 0; k < s.texels.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const double d = out.texels[s.texels[k] * 3 + c] - s.ref[k][c];
      e2 += d * d;
      r2 += s.ref[k][c] * s.ref[k][c];
    }
  return std::sqrt(e2 / r2);
}

// Floating-point operations per (output lane, entry) pair, counted from kernels/ggx_gather.cl
// (an fma counts 2): texel path 25, node path (two corrected kernel evaluations) 70.
constexpr double kTexelFlops = 25, kNodeFlops = 70;

opencl::RuntimeConfig Config(const Options& o) {
  opencl::RuntimeConfig c;
  c.cache_dir = o.cache_dir;
  return opencl::WithEnvironment(c);
}

int Startup(const Options& o) {
  auto t0 = Clock::now();
  opencl::Runtime rt(Config(o));
  const double init = MsSince(t0);
  t0 = Clock::now();
  const auto builds = rt.BuildAll();
  const double build = MsSince(t0);
  Executor ex(o.threads);
  const double warm = opencl::WarmUp(rt, ex);
  std::printf("  runtime %.0f ms, programs %.0f ms (", init, build);
  for (std::size_t k = 0; k < builds.size(); ++k)
    std::printf("%s%s %.0f", k ? ", " : "", builds[k].kernel.c_str(), builds[k].build_ms);
  std::printf("), first launches %.0f ms, total %.0f ms\n", warm, init + build + warm);
  return 0;
}

void MeasureStartup(const char* self) {
  char tmpl[] = "/tmp/probebake-bench-kcache-XXXXXX";
  const char* dir = mkdtemp(tmpl);
  if (!dir) return;
  std::printf("start-up with an empty PoCL cache (%s), then with it filled:\n", dir);
  for (const char* label : {"cold", "warm"}) {
    std::printf("%s:", label);
    std::fflush(stdout);
    const std::string cmd = std::string(self) + " --startup-only --cache-dir " + dir;
    if (std::system(cmd.c_str()) != 0) std::printf("  (failed)\n");
  }
  fs::remove_all(dir);
}

// The bench's job at face `face`: GGX levels face, face/2, ... min_size with cmgen's roughness per
// level (so both filter the same lobes), irradiance 32, SH 3, default profiles; `tolerance` (> 0)
// is the budget of both hierarchical outputs.
Job ChainJob(int face, int min_size, double tolerance, Profile profile = Profile::kDefault) {
  int levels = 0;
  for (int s = face; s >= min_size; s /= 2) ++levels;
  Job job;
  job.irradiance = IrradianceJob{};
  job.sh = ShJob{};
  job.specular = SpecularJob{};
  job.specular->profile = profile;
  if (tolerance > 0) {
    job.irradiance->tolerance = tolerance;
    job.specular->tolerance = tolerance;
  }
  for (int i = 0; i < levels; ++i) {
    SpecularLevelJob l;
    l.roughness = CmgenRoughness(i, levels);
    l.size = face >> i;
    job.specular->levels.push_back(l);
  }
  return job;
}

// Wall times of `runs` warm bakes (after one first bake); returns the median, the last result in
// *result.
double TimeBake(const Probe& probe, const Job& job, EngineContext& context, int runs,
                BakeResult* result, double* first_ms = nullptr) {
  NullJobControl control;
  std::vector<double> walls;
  for (int run = 0; run <= runs; ++run) {
    const auto t0 = Clock::now();
    *result = Bake(probe, job, context, control);
    walls.push_back(MsSince(t0));
  }
  if (first_ms) *first_ms = walls.front();
  std::vector<double> warm(walls.begin() + (runs > 0 ? 1 : 0), walls.end());
  std::sort(warm.begin(), warm.end());
  return warm[warm.size() / 2];
}

// One CSV row per (probe, method, parameter): bake time and the measured error of every level
// against the float64 reference samples, its worst level, and irradiance (empty when none).
struct Row {
  std::string probe, method;
  double param = 0, ms = 0;
  std::vector<double> level_err = {};  // filtered levels in order (the mirror level left out)
  double irradiance_err = -1;
  double Worst() const {
    double w = 0;
    for (double e : level_err) w = std::max(w, e);
    return w;
  }
};

void WriteRows(const std::string& path, const std::vector<Row>& rows) {
  if (path.empty()) return;
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "probebake_bench: cannot write %s\n", path.c_str());
    return;
  }
  std::fprintf(f, "probe,method,param,ms,worst_level_err,irradiance_err,level_errs\n");
  for (const Row& r : rows) {
    std::fprintf(f, "%s,%s,%g,%.3f,%.4e,", r.probe.c_str(), r.method.c_str(), r.param, r.ms,
                 r.Worst());
    if (r.irradiance_err >= 0) std::fprintf(f, "%.4e", r.irradiance_err);
    std::fprintf(f, ",");
    for (std::size_t k = 0; k < r.level_err.size(); ++k)
      std::fprintf(f, "%s%.4e", k ? " " : "", r.level_err[k]);
    std::fprintf(f, "\n");
  }
  std::fclose(f);
}

void BenchProbe(const Options& o, const std::string& path, opencl::Runtime& rt, Executor& ex,
                std::vector<Row>& rows) {
  auto t0 = Clock::now();
  InputOptions io;
  io.face_size = o.face;
  const Probe probe = LoadProbe(ReadFileBytes(path, {}), io, {}, path);
  const double load_ms = MsSince(t0);
  const std::string name = fs::path(path).stem().string();
  EngineContext context{ex, IdentityFor(&rt), &rt};
  NullJobControl control;
  std::printf("\n== %s: face %d (load + lat-long resample %.0f ms) on %s\n",
              fs::path(path).filename().c_str(), probe.cube.size, load_ms,
              rt.device_name().c_str());

  if (o.bake_only) {
    // Only our bakes: their times and stage breakdown (for profiling).
    for (double budget : o.budgets) {
      BakeResult result;
      double first = 0;
      const double ms =
          TimeBake(probe, ChainJob(o.face, o.min_size, budget), context, o.runs, &result, &first);
      std::printf("budget %-8.0e bake median %6.1f ms (first %.0f), stages of the last:", budget,
                  ms, first);
      for (const auto& [k, v] : result.timings_ms) std::printf(" %s %.1f", k.c_str(), v);
      std::printf("\n");
    }
    return;
  }
  // The float64 reference on samples of every filtered level and the irradiance map.
  const SourceTexels src = MakeSourceTexels(probe.cube);
  const Job chain = ChainJob(o.face, o.min_size, 0);
  std::vector<Sample> samples;
  std::vector<double> alphas;
  std::vector<int> sizes;
  double total_ref_s = 0;
  for (std::size_t i = 0; i < chain.specular->levels.size(); ++i) {
    const double r = *chain.specular->levels[i].roughness;
    if (r == 0.0) continue;
    const int size = *chain.specular->levels[i].size;
    samples.push_back(ReferenceSample(src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, r * r}, size,
                                      o.samples, ex));
    total_ref_s += samples.back().ms / 1000.0 * (6.0 * size * size) /
                   static_cast<double>(samples.back().texels.size());
    alphas.push_back(r * r);
    sizes.push_back(size);
  }
  const Sample irr = ReferenceSample(src, ReferenceLobe{ReferenceKernel::kCosine},
                                     kDefaultIrradianceSize, o.samples, ex);
  total_ref_s += irr.ms / 1000.0 * 6.0 * kDefaultIrradianceSize * kDefaultIrradianceSize /
                 static_cast<double>(irr.texels.size());
  const auto score = [&](const BakeResult& result, Row& row) {
    std::size_t k = 0;
    for (const SpecularLevelResult& l : result.specular) {
      if (l.kernel.type == LevelKernel::Type::kMirror) continue;
      row.level_err.push_back(RelRms(l.cube, samples[k++]));
    }
    if (result.irradiance) row.irradiance_err = RelRms(*result.irradiance, irr);
  };

  // Our bake per budget.
  std::printf(
      "budget   | bake median first | worst level | per filtered level (rel. RMS vs float64)"
      "            | irradiance | plans tried, manifest value / predicted of the worst\n");
  for (double budget : o.budgets) {
    BakeResult result;
    double first = 0;
    Row row{name, "hierarchical", budget};
    row.ms =
        TimeBake(probe, ChainJob(o.face, o.min_size, budget), context, o.runs, &result, &first);
    score(result, row);
    rows.push_back(row);
    double value = 0, predicted = 0;
    for (const SpecularLevelResult& l : result.specular) {
      if (!l.error_estimate) continue;
      if (l.error_estimate->value.value_or(0) >= value) {
        value = l.error_estimate->value.value_or(0);
        predicted = l.error_estimate->predicted.value_or(0);
      }
    }
    std::printf("%-8.0e | %6.0f ms %5.0f ms | %10.2e  |", budget, row.ms, first, row.Worst());
    for (double e : row.level_err) std::printf(" %8.2e", e);
    std::printf(" | %9.2e | ", row.irradiance_err);
    for (const SpecularLevelResult& l : result.specular)
      if (l.error_estimate) std::printf("%d", l.error_estimate->attempts);
    std::printf(" %d, %.2e / %.2e\n",
                result.irradiance_error ? result.irradiance_error->attempts : 0, value, predicted);
    std::fflush(stdout);
  }
  if (o.brute_force) {
    BakeResult result;
    Row row{name, "brute_force", 0};
    row.ms =
        TimeBake(probe, ChainJob(o.face, o.min_size, 0, Profile::kBruteForce), context, 0, &result);
    score(result, row);
    rows.push_back(row);
    std::printf("brute_force (specular; irradiance hierarchical): %.0f ms, worst level %.2e\n",
                row.ms, row.Worst());
  }
  {
    Row row{name, "reference", 0};
    row.ms = total_ref_s * 1000.0;
    rows.push_back(row);
    std::printf(
        "float64 reference (all levels and irradiance, extrapolated from %zu samples per "
        "output): %.1f s\n",
        o.samples, total_ref_s);
  }
  // cmgen at each sample count, same cube, same levels.
  for (int k : o.cmgen_samples) {
    if (o.cmgen.empty()) break;
    double ms = 0;
    const std::vector<CubeMap> c = RunCmgen(
        o, probe.cube, o.min_size, k,
        fs::temp_directory_path() / ("probebake-bench-cmgen-" + std::to_string(getpid())), &ms);
    Row row{name, "cmgen", static_cast<double>(k), ms};
    std::size_t n = 0;
    for (std::size_t i = 1; i < c.size() && n < samples.size(); ++i, ++n) {
      if (c[i].size != sizes[n]) break;
      row.level_err.push_back(RelRms(c[i], samples[n]));
    }
    if (row.level_err.size() != samples.size()) continue;
    rows.push_back(row);
    std::printf("cmgen %-5d samples   | %6.0f ms          | %10.2e  |", k, ms, row.Worst());
    for (double e : row.level_err) std::printf(" %8.2e", e);
    std::printf("\n");
  }

  // Where the time goes at the default budget: each GGX level alone.
  opencl::DeviceSource device(rt, probe.cube, ex, false);
  device.Pyramid();
  std::printf("default budget %.0e, per level (pyramid %.0f ms, built once per bake):\n",
              kDefaultSpecularTolerance, device.pyramid_ms());
  std::printf("%5s %6s | %8s %8s %8s %7s %9s %6s | %4s %7s\n", "size", "rough", "ms", "plan ms",
              "kern ms", "Gpairs", "GFLOP/s", "MB", "m0", "opening");
  for (std::size_t i = 0; i < alphas.size(); ++i) {
    const opencl::GgxBudgetPlan plan =
        opencl::GgxPlanForTolerance(kDefaultSpecularTolerance, alphas[i], probe.cube.size);
    opencl::FilterStats st;
    t0 = Clock::now();
    opencl::GgxGather(device, alphas[i], sizes[i], plan.options, control, &st);
    const double ms = MsSince(t0);
    const double texel_pairs = static_cast<double>(st.texel_pairs);
    const double node_pairs = static_cast<double>(st.pairs - st.texel_pairs);
    const double flops = texel_pairs * kTexelFlops + node_pairs * kNodeFlops;
    // Entries are read once per tile (16 lanes): 32 bytes per texel, 48 per node, plus the list.
    const double mb = (texel_pairs * 32.0 + node_pairs * 48.0) / 16.0 / 1e6;
    std::printf("%5d %6.3f | %8.1f %8.1f %8.1f %7.3f %9.1f %6.0f | %4d %7.2f\n", sizes[i],
                std::sqrt(alphas[i]), ms, st.plan_ms, st.kernel_ms,
                (texel_pairs + node_pairs) / 1e9, flops / (st.kernel_ms * 1e6), mb,
                plan.finest_level, plan.options.opening);
  }
}

// Cost against face size: the bench's chain at the default budget for each face size.
void BenchFaceSizes(const Options& o, const std::string& path, opencl::Runtime& rt, Executor& ex,
                    std::vector<Row>& rows) {
  EngineContext context{ex, IdentityFor(&rt), &rt};
  const std::string name = fs::path(path).stem().string();
  std::vector<double> lx, ly;
  std::printf("\n== %s: the chain at the default budgets against face size\n", name.c_str());
  for (int face : o.face_sizes) {
    InputOptions io;
    io.face_size = face;
    const Probe probe = LoadProbe(ReadFileBytes(path, {}), io, {}, path);
    BakeResult result;
    Row row{name, "face_size", static_cast<double>(face)};
    row.ms =
        TimeBake(probe, ChainJob(face, o.min_size, 0), context, std::max(1, o.runs / 2), &result);
    rows.push_back(row);
    std::printf("face %5d: %8.0f ms\n", face, row.ms);
    lx.push_back(std::log(face));
    ly.push_back(std::log(row.ms));
  }
  if (lx.size() >= 2) {
    // Least-squares slope of log time against log face size over the sizes from 256 up (below,
    // fixed costs dominate), or all of them when fewer than two are that large.
    std::vector<double> x, y;
    for (std::size_t k = 0; k < lx.size(); ++k)
      if (std::exp(lx[k]) >= 255.0) x.push_back(lx[k]), y.push_back(ly[k]);
    const bool all = x.size() < 2;
    if (all) x = lx, y = ly;
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
    mx /= static_cast<double>(x.size());
    my /= static_cast<double>(y.size());
    double sxy = 0, sxx = 0;
    for (std::size_t k = 0; k < x.size(); ++k)
      sxy += (x[k] - mx) * (y[k] - my), sxx += (x[k] - mx) * (x[k] - mx);
    std::printf("fitted growth: time ~ face^%.2f (%s; texels ~ face^2)\n", sxy / sxx,
                all ? "every face size" : "faces >= 256");
  }
}

// "a,b,c" as numbers of type T.
template <typename T>
std::vector<T> ParseList(const std::string& v) {
  std::vector<T> out;
  for (std::size_t p = 0; p < v.size();) {
    const std::size_t q = v.find(',', p);
    const std::string item = v.substr(p, q - p);
    out.push_back(static_cast<T>(std::is_integral_v<T> ? std::stoi(item) : std::stod(item)));
    p = q == std::string::npos ? v.size() : q + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    const auto next = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", s.c_str());
        std::exit(2);
      }
      return argv[++a];
    };
    if (s == "--face")
      o.face = std::stoi(next());
    else if (s == "--min-size")
      o.min_size = std::stoi(next());
    else if (s == "--runs")
      o.runs = std::stoi(next());
    else if (s == "--samples")
      o.samples = std::stoul(next());
    else if (s == "--cmgen")
      o.cmgen = next();
    else if (s == "--cmgen-samples")
      o.cmgen_samples = ParseList<int>(next());
    else if (s == "--no-cmgen") {
      o.cmgen.clear();
      o.cmgen_samples.clear();
    } else if (s == "--cache-dir")
      o.cache_dir = next();
    else if (s == "--threads")
      o.threads = static_cast<unsigned>(std::stoul(next()));
    else if (s == "--startup-only")
      o.startup_only = true;
    else if (s == "--skip-startup")
      o.skip_startup = true;
    else if (s == "--phong")
      o.phong = true;
    else if (s == "--phong-faces")
      o.phong_faces = ParseList<int>(next());
    else if (s == "--budgets")
      o.budgets = ParseList<double>(next());
    else if (s == "--face-sizes")
      o.face_sizes = ParseList<int>(next());
    else if (s == "--phong-chain")
      o.phong_chain = std::stoi(next());
    else if (s == "--bake-only")
      o.bake_only = true;
    else if (s == "--brute-force")
      o.brute_force = true;
    else if (s == "--csv")
      o.csv = next();
    else if (s == "--help" || s == "-h") {
      std::printf(
          "usage: %s PROBE... [--face 256] [--min-size 8] [--runs 5] [--samples 256]\n"
          "       [--cmgen /usr/bin/cmgen | --no-cmgen] [--cmgen-samples 256,512,1024,2048,4096]\n"
          "       [--budgets 1e-4,3e-4,1e-3,3e-3,1e-2,3e-2] [--brute-force]\n"
          "       [--face-sizes 64,128,256,512,1024] [--phong-chain 64] [--csv FILE]\n"
          "       [--bake-only]\n"
          "       [--cache-dir DIR] [--threads N] [--skip-startup]\n"
          "       [--phong [--phong-faces 32,64]]  (Phong family table, bench/phong_bench.h)\n",
          argv[0]);
      return 0;
    } else
      o.probes.push_back(s);
  }
  try {
    if (o.startup_only) return Startup(o);
    if (!o.skip_startup) MeasureStartup(argv[0]);
    if (o.probes.empty()) return 0;
    opencl::Runtime rt(Config(o));
    Executor ex(o.threads);
    rt.BuildAll();
    opencl::WarmUp(rt, ex);
    if (o.phong) return probebake::bench::PhongBench(o.probes, o.phong_faces, rt, ex);
    std::printf("device %s, driver %s, options \"%s\", %u threads\n", rt.device_name().c_str(),
                rt.driver_version().c_str(), rt.build_options().c_str(), ex.threads());
    if (!o.cmgen.empty() &&
        !CalibrateCmgen(
            o, fs::temp_directory_path() / ("probebake-bench-cmgen-" + std::to_string(getpid())))) {
      o.cmgen.clear();
      o.cmgen_samples.clear();
    }
    std::vector<Row> rows;
    for (const std::string& p : o.probes) BenchProbe(o, p, rt, ex, rows);
    if (!o.face_sizes.empty()) BenchFaceSizes(o, o.probes.front(), rt, ex, rows);
    if (o.phong_chain > 0) {
      // The Phong family on its resolution-matched chain (phong_bench.h), every probe.
      for (const std::string& path : o.probes) {
        const std::string name = fs::path(path).stem().string();
        std::printf(
            "\n== %s: Phong chain at source %d, per profile (budget): chain ms, worst "
            "level vs float64\n",
            name.c_str(), o.phong_chain);
        for (const auto& r :
             probebake::bench::PhongChainRows(path, o.phong_chain, o.budgets, rt, ex)) {
          std::printf("%-11s %-8.0e %9.1f ms %10.2e\n", r.profile.c_str(), r.budget, r.ms, r.worst);
          Row row{name, "phong" + std::to_string(o.phong_chain) + ":" + r.profile, r.budget, r.ms};
          if (r.profile != "reference") row.level_err = {r.worst};
          rows.push_back(row);
        }
      }
    }
    WriteRows(o.csv, rows);
    fs::remove_all(fs::temp_directory_path() /
                   ("probebake-bench-cmgen-" + std::to_string(getpid())));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebake_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
