// The loop of the budgeted profiles (engine/pipeline/budget.h BakeForBudget) with scripted plans
// and measurements, and the host memory pool that spares each bake fresh page faults
// (engine/base/host_memory.h).
#include "engine/pipeline/budget.h"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "engine/base/host_memory.h"
#include "engine/pipeline/cost.h"

namespace probebake::engine {
namespace {

struct Plan {
  double tolerance = 0;
  double predicted = 0;
};

// Runs BakeForBudget(budget) where the plan for tolerance t predicts t, the bake of a plan yields
// the errors errors32[plan] / errors256[plan] on 32 and on 256 texels, and plans are the same
// below `finest` (every tolerance under it gives the same plan). Records what ran.
struct Script {
  std::map<double, double> errors32, errors256;  // by plan tolerance
  double finest = 0;
  std::vector<double> baked;
  std::vector<int> measured;
  ErrorEstimate Run(double budget) {
    double current = 0;
    return BakeForBudget(
        budget,
        [&](double t) {
          return Plan{std::max(t, finest), std::max(t, finest)};
        },
        [](const Plan& a, const Plan& b) { return a.tolerance == b.tolerance; },
        [&](const Plan& p) {
          baked.push_back(p.tolerance);
          current = p.tolerance;
        },
        [&](int samples) {
          measured.push_back(samples);
          ErrorEstimate e;
          e.value = samples == kErrorSamples ? errors32[current] : errors256[current];
          e.samples = samples;
          return e;
        });
  }
};

TEST(BakeForBudget, WithinTheBudgetOnTheFirstSampleBakesOnce) {
  Script s;
  s.errors32[1e-3] = 9e-4;
  const ErrorEstimate e = s.Run(1e-3);
  EXPECT_EQ(s.baked, (std::vector<double>{1e-3}));
  EXPECT_EQ(s.measured, (std::vector<int>{kErrorSamples}));
  EXPECT_EQ(e.attempts, 1);
  EXPECT_EQ(*e.predicted, 1e-3);
  EXPECT_FALSE(e.plans_exhausted);
}

TEST(BakeForBudget, OverOnThirtyTwoTexelsButWithinOnMoreKeepsTheBake) {
  Script s;
  s.errors32[1e-3] = 5e-3;
  s.errors256[1e-3] = 4e-4;
  const ErrorEstimate e = s.Run(1e-3);
  EXPECT_EQ(s.baked.size(), 1u);
  EXPECT_EQ(s.measured, (std::vector<int>{kErrorSamples, kBudgetRecheckSamples}));
  EXPECT_EQ(*e.value, 4e-4);
  EXPECT_EQ(e.samples, kBudgetRecheckSamples);
  EXPECT_FALSE(e.plans_exhausted);
}

TEST(BakeForBudget, StillOverBakesOnceMoreForAQuarterOfTheBudget) {
  Script s;
  s.errors32[1e-3] = 5e-3;
  s.errors256[1e-3] = 2e-3;
  s.errors32[2.5e-4] = 3e-4;
  const ErrorEstimate e = s.Run(1e-3);
  EXPECT_EQ(s.baked, (std::vector<double>{1e-3, 2.5e-4}));
  EXPECT_EQ(e.attempts, 2);
  EXPECT_EQ(*e.predicted, 2.5e-4);
  EXPECT_EQ(*e.value, 3e-4);
  EXPECT_FALSE(e.plans_exhausted);
}

TEST(BakeForBudget, StopsAtTheLastPlanOrWhenNoFinerPlanExists) {
  Script over;  // over the budget with every plan: kBudgetAttempts plans, then exhausted
  for (double t : {1e-3, 2.5e-4, 6.25e-5}) over.errors32[t] = over.errors256[t] = 1e-2;
  const ErrorEstimate a = over.Run(1e-3);
  EXPECT_EQ(static_cast<int>(over.baked.size()), kBudgetAttempts);
  EXPECT_EQ(a.attempts, kBudgetAttempts);
  EXPECT_TRUE(a.plans_exhausted);

  Script same;  // the plan for a quarter of the budget is the same plan: no second bake
  same.finest = 1e-3;
  same.errors32[1e-3] = same.errors256[1e-3] = 1e-2;
  const ErrorEstimate b = same.Run(1e-3);
  EXPECT_EQ(same.baked.size(), 1u);
  EXPECT_EQ(b.attempts, 1);
  EXPECT_TRUE(b.plans_exhausted);
}

// A freed large block is kept and comes back to the next allocation of its rounded size (no new
// mapping, no page faults), zero-initialised by the vector like any other; the pool never holds
// more than kHostPoolBytes.
TEST(HostMemory, FreedLargeBlocksAreKeptAndReusedUpToTheCap) {
  using opencl::HostVector;
  const std::size_t block = std::size_t{4} << 20;  // a multiple of the 2 MiB rounding
  const std::size_t n = block / sizeof(float);
  const std::size_t before = opencl::PooledHostBytes();
  const float* first = nullptr;
  {
    HostVector<float> a(n, 7.0f);
    first = a.data();
  }
  EXPECT_EQ(opencl::PooledHostBytes(), before + block);
  HostVector<float> b(n);
  EXPECT_EQ(b.data(), first);
  EXPECT_EQ(opencl::PooledHostBytes(), before);
  EXPECT_EQ(b[0], 0.0f);
  EXPECT_EQ(b[n - 1], 0.0f);
  {
    std::vector<HostVector<float>> many;
    for (std::size_t k = 0; k < 2 * opencl::kHostPoolBytes / block; ++k) many.emplace_back(n);
  }
  EXPECT_LE(opencl::PooledHostBytes(), opencl::kHostPoolBytes);
  EXPECT_GE(opencl::PooledHostBytes(), opencl::kHostPoolBytes - block);
}

// Admission charges a tighter budget's gather work (cost.cpp BudgetWorkFactor): sqrt(1e-3 / t)
// below the default, the default's rate above it.
TEST(BudgetCost, ATighterBudgetIsChargedMoreWork) {
  ProbeShape shape;
  shape.width = 1024;
  shape.height = 512;
  shape.channels = 3;
  shape.layout = Layout::kLatLong;
  shape.native_face = 256;
  shape.face_size = 256;
  const auto work = [&](std::optional<double> tolerance) {
    Job job;
    job.specular = SpecularJob{};
    job.specular->tolerance = tolerance;
    SpecularLevelJob level;
    level.roughness = 0.2;
    level.size = 128;
    job.specular->levels.push_back(level);
    return EstimateJobCost(job, shape, /*opencl=*/true).work_seconds;
  };
  const double base = work(std::nullopt);
  EXPECT_EQ(work(kDefaultSpecularTolerance), base);
  EXPECT_EQ(work(1e-2), base);
  EXPECT_GT(work(1e-4), base);
  EXPECT_GT(work(1e-4), work(3e-4));
}

}  // namespace
}  // namespace probebake::engine
