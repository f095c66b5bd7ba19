// The error budget of the hierarchical profiles (`specular.tolerance`, `irradiance.tolerance`;
// engine/hierarchy/gather_plan.h GgxPlanForTolerance, IrradiancePlanForTolerance): whole bakes
// through Bake() at several budgets on the bundled probes and the hard cases, every output texel
// against the float64 reference.
//
// What the bake promises: each budgeted output's error_estimate (relative RMS on 32 fixed texels
// against the float32 brute force, measured again on 256 when over) is within the budget, unless
// its plans ran out (plans_exhausted). What this test measures is the error over every texel
// against the float64 reference, E. It differs from the bake's estimate by
//   - sampling: 32 texels estimate E^2 with a relative standard error of about sqrt(2 / 32) =
//     0.25 for light-tailed errors, i.e. E within about +-12 %; we allow 50 %, four such
//     deviations: E <= 1.5 budget. Errors are heavy-tailed where a few bright texels dominate
//     (the corner sun, the hot texel): those cases are here to check that the allowance holds
//     for them too (the test prints E and the estimate of every output);
//   - the brute force's own distance from the float64 reference, at most 1e-4 relative RMS
//     (opencl_brute_force_test.cpp), added.
// So every output must have E <= 1.5 budget + 1e-4. And the work falls as the budget grows: the
// plans' terms per output never grow with the budget.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/base/executor.h"
#include "engine/filters/reference.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/bake.h"
#include "support/engine_cases.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

using test_support::BundledProbes;
using test_support::CornerSun;
using test_support::ProbeOfCube;
using test_support::TestExecutor;
using test_support::TestRuntime;

constexpr double kSampling = 1.5;          // see the file comment
constexpr double kBruteForceBound = 1e-4;  // opencl_brute_force_test.cpp

double RelRms(const CubeMap& out, const CubeMap& ref) {
  double e2 = 0, r2 = 0;
  for (std::size_t k = 0; k < out.texels.size(); ++k) {
    const double d = out.texels[k] - static_cast<double>(ref.texels[k]);
    e2 += d * d;
    r2 += static_cast<double>(ref.texels[k]) * ref.texels[k];
  }
  return std::sqrt(e2 / r2);
}

struct Case {
  std::string name;
  CubeMap cube;
};

std::vector<Case> Cases() {
  std::vector<Case> cases;
  for (auto& [name, cube] : BundledProbes(64)) cases.push_back({name, std::move(cube)});
  cases.push_back({"corner sun 1e6", CornerSun(64)});
  CubeMap hot(32);
  for (int c = 0; c < 3; ++c) hot.Texel(kPosX, 16, 0)[c] = 1e3f;
  for (float& v : hot.texels) v += 1e-3f;  // a dark sky, so every output has a reference
  cases.push_back({"hot texel on an edge", std::move(hot)});
  CubeMap checker(64);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < 64; ++j)
      for (int i = 0; i < 64; ++i)
        for (int c = 0; c < 3; ++c) checker.Texel(f, i, j)[c] = ((i + j + f) % 2) ? 2.0f : 0.0f;
  cases.push_back({"texel checkerboard", std::move(checker)});
  return cases;
}

// Levels from near-mirror to rough (sizes within a 64 or 32 source), irradiance 16.
constexpr struct {
  double roughness;
  int size;
} kLevels[] = {{0.1, 32}, {0.2, 16}, {0.35, 16}, {0.5, 8}, {1.0, 4}};

TEST(ErrorBudget, EveryOutputWithinItsBudget) {
  NullJobControl control;
  Executor& executor = TestExecutor();
  EngineContext context{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  for (Case& c : Cases()) {
    const SourceTexels src = MakeSourceTexels(c.cube);
    std::vector<CubeMap> ref;
    for (const auto& l : kLevels) {
      ref.push_back(ReferenceFilterCube(
          src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, l.roughness * l.roughness},
          std::min(l.size, c.cube.size), executor, control, "ref", 0, 0));
    }
    const CubeMap ref_irradiance = ReferenceFilterCube(src, ReferenceLobe{ReferenceKernel::kCosine},
                                                       16, executor, control, "ref", 0, 0);
    const Probe probe = ProbeOfCube(c.cube);
    for (double budget : {3e-4, 1e-3, 1e-2}) {
      Job job;
      job.irradiance = IrradianceJob{16, Profile::kHierarchical, budget};
      job.specular = SpecularJob{};
      job.specular->profile = Profile::kHierarchical;
      job.specular->tolerance = budget;
      for (const auto& l : kLevels) {
        SpecularLevelJob level;
        level.roughness = l.roughness;
        level.size = std::min(l.size, c.cube.size);
        job.specular->levels.push_back(level);
      }
      const BakeResult r = Bake(probe, job, context, control);
      const double allowed = kSampling * budget + kBruteForceBound;
      for (std::size_t i = 0; i < r.specular.size(); ++i) {
        const ErrorEstimate& e = *r.specular[i].error_estimate;
        EXPECT_EQ(e.bound, budget);
        ASSERT_TRUE(e.value.has_value());
        if (!e.plans_exhausted) {
          EXPECT_LE(*e.value, budget) << c.name << ", level " << i << ", budget " << budget;
        }
        const double err = RelRms(r.specular[i].cube, ref[i]);
        EXPECT_LE(err, allowed) << c.name << ", level " << i << " (roughness "
                                << kLevels[i].roughness << "), budget " << budget << ", estimate "
                                << *e.value << ", predicted " << e.predicted.value_or(-1)
                                << ", plans " << e.attempts;
        std::printf(
            "%-22s budget %.0e level %zu: all texels %.2e, estimate %.2e, predicted "
            "%.2e, plans %d\n",
            c.name.c_str(), budget, i, err, *e.value, e.predicted.value_or(-1), e.attempts);
      }
      const double err = RelRms(*r.irradiance, ref_irradiance);
      EXPECT_LE(err, allowed) << c.name << ", irradiance, budget " << budget;
      ASSERT_TRUE(r.irradiance_error && r.irradiance_error->value);
      if (!r.irradiance_error->plans_exhausted) {
        EXPECT_LE(*r.irradiance_error->value, budget) << c.name << ", irradiance";
      }
      std::printf("%-22s budget %.0e irradiance: all texels %.2e, estimate %.2e\n", c.name.c_str(),
                  budget, err, *r.irradiance_error->value);
    }
  }
}

// A larger budget never costs more terms (the GGX plans of the bench's chain on a probe of face
// 256, and the irradiance plan's terminator face never grows).
TEST(ErrorBudget, WorkFallsAsTheBudgetGrows) {
  const auto probes = BundledProbes(256);
  ASSERT_FALSE(probes.empty());
  const CubeMap& cube = probes.front().second;
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  const opencl::MomentPyramid& pyramid = device.Pyramid();
  const double budgets[] = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1};
  for (const auto& [roughness, size] : {std::pair{0.106, 128}, {0.225, 64}, {0.553, 16}}) {
    const double alpha = roughness * roughness;
    const opencl::TileSet tiles = opencl::MakeTileSet(size);
    std::size_t previous = SIZE_MAX;
    for (double budget : budgets) {
      const opencl::GgxBudgetPlan p = opencl::GgxPlanForTolerance(budget, alpha, cube.size);
      EXPECT_LE(p.predicted, budget * (1 + 1e-12)) << "roughness " << roughness;
      const opencl::GatherPlan plan =
          opencl::BuildGgxPlan(pyramid, tiles, alpha, p.options, TestExecutor());
      EXPECT_LE(plan.terms, previous) << "roughness " << roughness << ", budget " << budget;
      std::printf("roughness %.3f budget %.0e: m0 %d opening %.2f, %zu terms\n", roughness, budget,
                  p.finest_level, p.options.opening, plan.terms);
      previous = plan.terms;
    }
  }
  for (std::size_t k = 1; k < std::size(budgets); ++k) {
    EXPECT_GE(opencl::IrradiancePlanForTolerance(budgets[k - 1], 256).options.terminator_face,
              opencl::IrradiancePlanForTolerance(budgets[k], 256).options.terminator_face);
  }
}

}  // namespace
}  // namespace probebake::engine
