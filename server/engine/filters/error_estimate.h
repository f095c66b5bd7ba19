// How an approximate output's error is measured and reported (the manifest's `error_estimate`,
// CONVENTIONS.md "The manifest"): relative RMS over a fixed sample of texels against a reference.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "engine/cubemap/cubemap.h"

namespace probebake::engine {

// How far an approximate output is from the reference, as the manifest reports it
// (`error_estimate`): measured on this bake where `samples` > 0, else the profile's documented
// bound (from the unit tests and the benchmark on the probes).
struct ErrorEstimate {
  std::string metric = "relative_rms";  // sqrt(sum (out - ref)^2 / sum ref^2) over sampled RGB
  std::optional<double> value;          // measured on this bake
  std::optional<double> max_texel;      // largest per-texel sqrt(sum_c (out-ref)^2 / sum_c ref^2)
  int samples = 0;                      // output texels measured
  std::string against;                  // what `ref` is
  double bound = 0.0;                   // documented bound of the profile
  std::string bound_source;             // where the bound is established
  // Budgeted profiles (hierarchical, phong, bent_phong): the plan's modelled error and the plans
  // tried (a measured value over the budget bakes again with the plan for a quarter of the budget,
  // at most kBudgetAttempts plans); plans_exhausted when the last plan was kept because no further
  // one was allowed or the finer plan would have been the same.
  std::optional<double> predicted;
  int attempts = 0;
  bool plans_exhausted = false;
};

// Texels an approximate output's estimate is measured on.
inline constexpr int kErrorSamples = 32;

// Plans a budgeted output tries at most (ErrorEstimate::attempts): one retry, since an estimate
// over the budget is measured again on kBudgetRecheckSamples first (a retry is then rare, and the
// admission estimate, cost.h, charges the first plan).
inline constexpr int kBudgetAttempts = 2;
// Texels a budgeted output over its budget on the first sample is measured on again before it is
// baked again (ErrorSampleTexels: the first sample's texels come first).
inline constexpr int kBudgetRecheckSamples = 256;

// The texels an error estimate samples: `count` of the 6 size^2 texels of a cube from a fixed
// generator seeded by the size (the same bake gives the same manifest).
std::vector<std::size_t> ErrorSampleTexels(int size, int count);

// Fills `e.samples`, `e.value` and `e.max_texel` from the sampled `texels` of `out` and their
// reference values `ref` (same order).
void ScoreSampledTexels(const CubeMap& out, const std::vector<std::size_t>& texels,
                        const std::vector<std::array<double, 3>>& ref, ErrorEstimate& e);

}  // namespace probebake::engine
