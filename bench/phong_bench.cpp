#include "phong_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>

#include "engine/pipeline/bake.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/edge_fixup.h"
#include "engine/job/job.h"
#include "engine/math/lod.h"
#include "engine/opencl/filters.h"
#include "engine/pipeline/phong_bake.h"
#include "engine/image/probe.h"
#include "engine/filters/reference.h"
#include "engine/filters/seams.h"

namespace probebake::bench {

namespace {

using namespace engine;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

struct Combo {
  Profile profile;
  EdgeFixup fixup;
};

double RelRms(const CubeMap& out, const CubeMap& ref) {
  double e2 = 0, r2 = 0;
  for (std::size_t k = 0; k < out.texels.size(); ++k) {
    const double d = static_cast<double>(out.texels[k]) - ref.texels[k];
    e2 += d * d;
    r2 += static_cast<double>(ref.texels[k]) * ref.texels[k];
  }
  return r2 > 0 ? std::sqrt(e2 / r2) : 0.0;
}

// The float64 reference of one level at the directions `spec` filters it for (no value fix-up).
CubeMap ReferenceAt(const SourceTexels& src, const SpecularJob& spec, double p, int size,
                    Executor& ex) {
  std::vector<glm::dvec3> dirs = SpecularFilterDirections(spec, size);
  if (dirs.empty()) dirs = CubeDirections(size);
  CubeMap out(size);
  const ReferenceLobe lobe{ReferenceKernel::kPhong, p, 0.0};
  ex.ParallelFor(dirs.size(), 16, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t t = lo; t < hi; ++t) {
      const auto v = ReferenceFilterAt(src, lobe, dirs[t]);
      for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[c]);
    }
  });
  return out;
}

constexpr int kRepeats = 3;

// A probe at source face `face` with what its resolution-matched Phong chain needs: the float64
// texels, the chain's exponents (levels = log2 face + 1) and the device source with its pyramid.
struct ChainSource {
  ChainSource(const std::string& path, int face, opencl::Runtime& runtime, Executor& ex)
      : probe(Load(path, face)),
        src(MakeSourceTexels(probe.cube)),
        levels(LevelCount(face)),
        p(PhongChainExponents(face, levels)),
        device(runtime, probe.cube, ex, 0) {
    device.Pyramid();
  }
  static Probe Load(const std::string& path, int face) {
    InputOptions io;
    io.face_size = face;
    return LoadProbe(ReadFileBytes(path, {}), io, {}, path);
  }
  static int LevelCount(int face) {
    int n = 1;
    while ((face >> n) >= 1) ++n;
    return n;
  }
  const Probe probe;
  const SourceTexels src;
  const int levels;
  const std::vector<double> p;
  opencl::DeviceSource device;
};

}  // namespace

int PhongBench(const std::vector<std::string>& probes, const std::vector<int>& faces,
               opencl::Runtime& runtime, Executor& ex) {
  const std::vector<Combo> combos = {
      {Profile::kReference, EdgeFixup::kNone},  {Profile::kPhong, EdgeFixup::kNone},
      {Profile::kPhong, EdgeFixup::kBlend},     {Profile::kPhong, EdgeFixup::kBlend2},
      {Profile::kPhong, EdgeFixup::kBent},      {Profile::kPhong, EdgeFixup::kWarp},
      {Profile::kBentPhong, EdgeFixup::kNone},  {Profile::kBentPhong, EdgeFixup::kBlend2},
      {Profile::kBox, EdgeFixup::kNone},        {Profile::kBox, EdgeFixup::kBlend},
      {Profile::kBox, EdgeFixup::kWarp},        {Profile::kGaussian, EdgeFixup::kNone},
      {Profile::kGaussian, EdgeFixup::kBlend2}, {Profile::kGaussian, EdgeFixup::kWarp},
  };
  NullJobControl control;
  for (const std::string& path : probes) {
    for (int face : faces) {
      std::string per_level;  // the per-level seam rows, printed after the main table
      ChainSource chain(path, face, runtime, ex);
      const CubeMap& cube = chain.probe.cube;
      const SourceTexels& src = chain.src;
      const int levels = chain.levels;
      const std::vector<double>& p = chain.p;
      opencl::DeviceSource& device = chain.device;
      std::printf("\n%s, source %dx%dx6, chain of %d levels (p = %.0f .. %.4g), %u threads\n",
                  path.c_str(), face, face, levels, p[0], p.back(), ex.threads());
      // Warm-up: PoCL compiles each kernel at its first launch; keep that out of the timings.
      {
        SpecularJob warm;
        warm.lobe = Lobe::kPhong;
        warm.profile = Profile::kPhong;
        warm.cutoff_epsilon = kDefaultPhongCutoffEpsilon;
        SpecularLevelJob level;
        level.size = 4;
        level.kernel.type = LevelKernel::Type::kPhong;
        level.kernel.exponent = 4.0;
        const LevelFilterContext ctx{cube, &src, &device, ex, control, 1, 1, 0};
        (void)FilterSpecularLevel(warm, level, ctx);
      }
      std::printf("%-11s %-7s %9s %9s %9s %9s %9s | level 1 (face %d, p %.4g): %9s %9s %9s %9s "
                  "%9s %9s %9s\n",
                  "profile", "fixup", "chain_ms", "err_mean", "err_max", "err_1x1", "err/bound",
                  face / 2, p[1],
                  "err", "S0_max", "S0_rms", "S1_max", "S1_rms", "gt_edge", "gt_inner");
      for (const Combo& combo : combos) {
        SpecularJob spec;
        spec.lobe = Lobe::kPhong;
        spec.profile = combo.profile;
        spec.edge_fixup = combo.fixup;
        spec.size = face;
        if (combo.profile == Profile::kPhong || combo.profile == Profile::kBentPhong)
          spec.cutoff_epsilon = kDefaultPhongCutoffEpsilon;
        std::vector<CubeMap> out;
        std::vector<double> bounds;
        if (combo.profile == Profile::kBox || combo.profile == Profile::kGaussian) {
          // Memoised per process (the same level spec asks again on every bake): warm it.
          for (int m = 0; m < levels; ++m)
            (void)PointLightBound(combo.profile, p[m], face >> m, face, combo.fixup, ex);
        }
        // The fastest of kRepeats runs (one for the float64 reference): a short chain's time is
        // otherwise at the mercy of the scheduler.
        const int repeats = combo.profile == Profile::kReference ? 1 : kRepeats;
        double ms = 0.0;
        for (int run = 0; run < repeats; ++run) {
          out.clear();
          bounds.clear();
          const auto t0 = Clock::now();
          for (int m = 0; m < levels; ++m) {
            SpecularLevelJob level;
            level.size = face >> m;
            level.kernel.type = LevelKernel::Type::kPhong;
            level.kernel.exponent = p[m];
            const LevelFilterContext ctx{cube, &src, &device, ex, control, m + 1, levels,
                                         static_cast<std::size_t>(m)};
            LevelFilterResult r = FilterSpecularLevel(spec, level, ctx);
            out.push_back(std::move(r.cube));
            bounds.push_back(r.error_estimate ? r.error_estimate->bound : 0.0);
          }
          const double t = MsSince(t0);
          ms = run == 0 ? t : std::min(ms, t);
        }
        double worst = 0, mean = 0, e1x1 = 0, e1 = 0, ratio = 0;
        SeamMetrics sm;
        GroundTruthSeamError gt;
        for (int m = 0; m < levels; ++m) {
          const CubeMap ref = ReferenceAt(src, spec, p[m], face >> m, ex);
          const double e = RelRms(out[m], ref);
          if ((face >> m) > 1) worst = std::max(worst, e);
          if ((face >> m) == 1) e1x1 = e;
          mean += e / levels;
          // The recorded bound is on the filtered values, before the fix-up's value changes
          // (blend / blend2, and any fix-up's six-face average of a 1x1 level).
          const bool values_changed = combo.fixup == EdgeFixup::kBlend ||
                                      combo.fixup == EdgeFixup::kBlend2 ||
                                      (combo.fixup != EdgeFixup::kNone && (face >> m) == 1);
          if (bounds[m] > 0.0 && !values_changed) ratio = std::max(ratio, e / bounds[m]);
          if ((face >> m) >= 2) {
            const SeamMetrics lm = MeasureSeams(out[m]);
            char cell[64];
            std::snprintf(cell, sizeof cell, " %4d: %8.2e %8.2e %8.2e %8.2e |", face >> m, lm.s0,
                          lm.s0_rms, lm.s1, lm.s1_rms);
            if (m == 0) {
              char head[32];
              std::snprintf(head, sizeof head, "%-11s %-7s |",
                            std::string(ProfileName(combo.profile)).c_str(),
                            std::string(EdgeFixupName(combo.fixup)).c_str());
              per_level += head;
            }
            per_level += cell;
          }
          if (m == 1) {
            e1 = e;
            sm = MeasureSeams(out[m]);
            const ReferenceLobe lobe{ReferenceKernel::kPhong, p[m], 0.0};
            const EdgeFixup lookup = combo.fixup == EdgeFixup::kWarp ? EdgeFixup::kWarp
                                                                     : EdgeFixup::kNone;
            gt = MeasureSeamsAgainstReference(
                out[m], lookup,
                [&](const glm::dvec3& d) { return ReferenceFilterAt(src, lobe, d); }, {}, &ex);
          }
        }
        std::printf(
            "%-11s %-7s %9.1f %9.2e %9.2e %9.2e %9.2e | %*s %9.2e %9.2e %9.2e %9.2e %9.2e %9.2e "
            "%9.2e\n",
            std::string(ProfileName(combo.profile)).c_str(),
            std::string(EdgeFixupName(combo.fixup)).c_str(), ms, mean, worst, e1x1, ratio, 27, "",
            e1,
            sm.s0, sm.s0_rms, sm.s1, sm.s1_rms, gt.near_max, gt.interior_max);
        per_level += "\n";
        std::fflush(stdout);
      }
      std::printf("\nper-level seams (face: S0_max S0_rms S1_max S1_rms), %s, source %d\n%s",
                  path.c_str(), face, per_level.c_str());
    }
  }
  return 0;
}

std::vector<PhongChainRow> PhongChainRows(const std::string& path, int face,
                                          const std::vector<double>& budgets,
                                          opencl::Runtime& runtime, Executor& ex) {
  NullJobControl control;
  ChainSource chain(path, face, runtime, ex);
  const CubeMap& cube = chain.probe.cube;
  const SourceTexels& src = chain.src;
  const int levels = chain.levels;
  const std::vector<double>& p = chain.p;
  opencl::DeviceSource& device = chain.device;
  SpecularJob base;
  base.lobe = Lobe::kPhong;
  base.size = face;
  // The reference at the directions each profile filters for (bent_phong bends its own).
  std::vector<CubeMap> ref, bent_ref;
  const auto t0 = Clock::now();
  for (int m = 0; m < levels; ++m) ref.push_back(ReferenceAt(src, base, p[m], face >> m, ex));
  std::vector<PhongChainRow> rows = {{"reference", 0, MsSince(t0), 0}};
  SpecularJob bent = base;
  bent.profile = Profile::kBentPhong;
  for (int m = 0; m < levels; ++m) bent_ref.push_back(ReferenceAt(src, bent, p[m], face >> m, ex));
  const auto run = [&](Profile profile, double budget) {
    SpecularJob spec = base;
    spec.profile = profile;
    if (profile == Profile::kPhong || profile == Profile::kBentPhong) {
      spec.cutoff_epsilon = kDefaultPhongCutoffEpsilon;
      spec.tolerance = budget;
    } else {
      for (int m = 0; m < levels; ++m)
        (void)PointLightBound(profile, p[m], face >> m, face, EdgeFixup::kNone, ex);
    }
    PhongChainRow row{std::string(ProfileName(profile)), budget, 0, 0};
    std::vector<CubeMap> out;
    for (int r = 0; r < kRepeats + 1; ++r) {  // the first run warms kernels up
      out.clear();
      const auto t1 = Clock::now();
      for (int m = 0; m < levels; ++m) {
        SpecularLevelJob level;
        level.size = face >> m;
        level.kernel.type = LevelKernel::Type::kPhong;
        level.kernel.exponent = p[m];
        const LevelFilterContext ctx{cube,    &src,  &device, ex,
                                     control, m + 1, levels,  static_cast<std::size_t>(m)};
        out.push_back(FilterSpecularLevel(spec, level, ctx).cube);
      }
      const double t = MsSince(t1);
      if (r == 1 || (r > 1 && t < row.ms)) row.ms = t;
    }
    const std::vector<CubeMap>& truth = profile == Profile::kBentPhong ? bent_ref : ref;
    for (int m = 0; m < levels; ++m)
      if ((face >> m) > 1) row.worst = std::max(row.worst, RelRms(out[m], truth[m]));
    rows.push_back(row);
  };
  for (double b : budgets) run(Profile::kPhong, b);
  for (double b : budgets) run(Profile::kBentPhong, b);
  run(Profile::kBox, 0);
  run(Profile::kGaussian, 0);
  return rows;
}

}  // namespace probebake::bench
