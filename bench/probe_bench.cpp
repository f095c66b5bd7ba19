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
#include <vector>

#include "engine/pipeline/bake.h"
#include "engine/cubemap/cubemap.h"
#include "engine/base/executor.h"
#include "engine/image/image.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/image/probe.h"
#include "engine/filters/reference.h"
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
  std::vector<int> cmgen_samples = {1024, 4096};
  std::string cache_dir;
  unsigned threads = 0;
  bool startup_only = false;
  bool skip_startup = false;
  bool phong = false;                 // --phong: the Phong family table (phong_bench.h)
  std::vector<int> phong_faces = {32, 64};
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

void BenchProbe(const Options& o, const std::string& path, opencl::Runtime& rt, Executor& ex) {
  auto t0 = Clock::now();
  InputOptions io;
  io.face_size = o.face;
  const Probe probe = LoadProbe(ReadFileBytes(path, {}), io, {}, path);
  const double load_ms = MsSince(t0);

  // The job: GGX levels face, face/2, ... min_size with cmgen's roughness per level (so both
  // filter the same lobes), irradiance 32, SH 3, default profiles.
  int levels = 0;
  for (int s = o.face; s >= o.min_size; s /= 2) ++levels;
  Job job;
  job.irradiance = IrradianceJob{};
  job.sh = ShJob{};
  job.specular = SpecularJob{};
  for (int i = 0; i < levels; ++i) {
    SpecularLevelJob l;
    l.roughness = CmgenRoughness(i, levels);
    l.size = o.face >> i;
    job.specular->levels.push_back(l);
  }
  NullJobControl control;
  EngineContext context{ex, IdentityFor(&rt), &rt};
  std::vector<double> walls;
  BakeResult result;
  for (int run = 0; run <= o.runs; ++run) {
    t0 = Clock::now();
    result = Bake(probe, job, context, control);
    walls.push_back(MsSince(t0));
  }
  const double first = walls.front();
  std::vector<double> warm(walls.begin() + 1, walls.end());
  std::sort(warm.begin(), warm.end());
  std::printf("\n== %s: face %d (load + lat-long resample %.0f ms)\n",
              fs::path(path).filename().c_str(), probe.cube.size, load_ms);
  std::printf(
      "bake, default profiles on %s: first %.0f ms, warm min %.0f ms, median %.0f ms (%d runs)\n",
      rt.device_name().c_str(), first, warm.front(), warm[warm.size() / 2], o.runs);
  std::printf("  stages of the last run (ms):");
  for (const auto& [k, v] : result.timings_ms) std::printf(" %s %.0f", k.c_str(), v);
  std::printf("\n");

  // Per-level breakdown, the float64 reference on samples, cmgen.
  const SourceTexels src = MakeSourceTexels(probe.cube);
  std::map<int, std::vector<CubeMap>> cmgen;
  std::map<int, double> cmgen_ms;
  for (int k : o.cmgen_samples) {
    if (o.cmgen.empty()) break;
    cmgen[k] =
        RunCmgen(o, probe.cube, o.min_size, k,
                 fs::temp_directory_path() / ("probebake-bench-cmgen-" + std::to_string(getpid())),
                 &cmgen_ms[k]);
  }
  opencl::DeviceSource device(rt, probe.cube, ex, false);
  device.Pyramid();
  std::printf("  pyramid %.0f ms\n", device.pyramid_ms());
  std::printf("%5s %5s %6s | %8s %8s %8s %7s %9s %6s | %10s | ", "level", "size", "rough",
              "ours ms", "plan ms", "kern ms", "Gpairs", "GFLOP/s", "MB", "ours err");
  for (int k : o.cmgen_samples) std::printf("cmgen%-5d err  ratio | ", k);
  std::printf("ref est. s  ratio\n");
  double total_ref_s = 0, total_ours_ms = 0;
  for (int i = 0; i < levels; ++i) {
    const SpecularLevelJob& l = result.job.specular->levels[i];
    const CubeMap& ours = result.specular[i].cube;
    const int size = *l.size;
    if (l.kernel.type == LevelKernel::Type::kMirror) {
      std::printf("%5d %5d %6.3f | mirror level: the source itself\n", i, size, 0.0);
      continue;
    }
    opencl::FilterStats st;
    t0 = Clock::now();
    const CubeMap again =
        opencl::GgxGather(device, l.kernel.alpha, size, opencl::GgxPlanOptions{}, control, &st);
    const double ms = MsSince(t0);
    total_ours_ms += ms;
    const double texel_pairs = static_cast<double>(st.texel_pairs);
    const double node_pairs = static_cast<double>(st.pairs - st.texel_pairs);
    const double flops = texel_pairs * kTexelFlops + node_pairs * kNodeFlops;
    // Entries are read once per tile (16 lanes): 32 bytes per texel, 48 per node, plus the list.
    const double mb = (texel_pairs * 32.0 + node_pairs * 48.0) / 16.0 / 1e6;
    const ReferenceLobe lobe{ReferenceKernel::kGgx, 0.0, l.kernel.alpha};
    const Sample s = ReferenceSample(src, lobe, size, o.samples, ex);
    const double ref_s = s.ms / 1000.0 * (6.0 * size * size) / static_cast<double>(s.texels.size());
    total_ref_s += ref_s;
    const double err = RelRms(ours, s);
    std::printf("%5d %5d %6.3f | %8.1f %8.1f %8.1f %7.3f %9.1f %6.0f | %10.2e | ", i, size,
                l.kernel.roughness, ms, st.plan_ms, st.kernel_ms, (texel_pairs + node_pairs) / 1e9,
                flops / (st.kernel_ms * 1e6), mb, err);
    for (int k : o.cmgen_samples) {
      const auto& c = cmgen[k];
      if (static_cast<int>(c.size()) > i && c[i].size == size) {
        const double ce = RelRms(c[i], s);
        std::printf("%10.2e %6.0fx | ", ce, ce / err);
      } else {
        std::printf("%10s %7s | ", "-", "-");
      }
    }
    std::printf("%9.1f %6.0fx\n", ref_s, ref_s * 1000.0 / ms);
  }
  // Irradiance and SH against the reference.
  {
    const Sample s = ReferenceSample(src, ReferenceLobe{ReferenceKernel::kCosine},
                                     result.irradiance->size, o.samples, ex);
    std::printf(
        "irradiance %d: %.0f ms, relative RMS %.2e vs reference (sample of %zu; reference est. "
        "%.1f s)\n",
        result.irradiance->size, result.timings_ms["irradiance"], RelRms(*result.irradiance, s),
        s.texels.size(),
        s.ms / 1000.0 * 6.0 * result.irradiance->size * result.irradiance->size /
            static_cast<double>(s.texels.size()));
    t0 = Clock::now();
    const ShCoefficients ref = ReferenceShProject(src, result.sh->order, ex);
    const double ref_ms = MsSince(t0);
    double worst = 0;
    for (std::size_t k = 0; k < ref.c.size(); ++k)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(ref.c[k][c] - result.sh->c[k][c]) / std::abs(ref.c[0][c]));
    std::printf(
        "sh order %d: %.0f ms, max |error| / L00 %.2e vs reference (reference %.0f ms on the "
        "CPU)\n",
        result.sh->order, result.timings_ms["sh"], worst, ref_ms);
  }
  std::printf("specular levels: ours %.0f ms in total vs reference est. %.0f s (%.0fx)",
              total_ours_ms, total_ref_s, total_ref_s * 1000.0 / total_ours_ms);
  for (int k : o.cmgen_samples)
    std::printf("; cmgen %d samples %.0f ms (all %d levels)", k, cmgen_ms[k], levels);
  std::printf("\n");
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
    else if (s == "--cmgen-samples") {
      o.cmgen_samples.clear();
      std::string v = next();
      for (std::size_t p = 0; p < v.size();) {
        const std::size_t q = v.find(',', p);
        o.cmgen_samples.push_back(std::stoi(v.substr(p, q - p)));
        p = q == std::string::npos ? v.size() : q + 1;
      }
    } else if (s == "--no-cmgen") {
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
    else if (s == "--phong-faces") {
      o.phong_faces.clear();
      std::string v = next();
      for (std::size_t p = 0; p < v.size();) {
        const std::size_t q = v.find(',', p);
        o.phong_faces.push_back(std::stoi(v.substr(p, q - p)));
        p = q == std::string::npos ? v.size() : q + 1;
      }
    }
    else if (s == "--help" || s == "-h") {
      std::printf(
          "usage: %s PROBE... [--face 256] [--min-size 8] [--runs 5] [--samples 256]\n"
          "       [--cmgen /usr/bin/cmgen | --no-cmgen] [--cmgen-samples 1024,4096]\n"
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
    for (const std::string& p : o.probes) BenchProbe(o, p, rt, ex);
    fs::remove_all(fs::temp_directory_path() /
                   ("probebake-bench-cmgen-" + std::to_string(getpid())));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebake_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
