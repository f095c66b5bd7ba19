// Baking an output for an error budget (docs/opencl.md, "Error budget"): the one loop the budgeted
// profiles share (phong_bake.cpp for specular levels, bake_stages.cpp for the irradiance map).
#pragma once

#include "engine/filters/error_estimate.h"

namespace probebake::engine {

// Bakes with the plan for `budget`, measures the result on kErrorSamples texels and, when that is
// over the budget, again on kBudgetRecheckSamples (the same texels first: a few texels beside a
// bright light can make a small sample a poor one); still over, bakes once more with the plan for a
// quarter of the budget, up to kBudgetAttempts plans, unless that plan is the same
// (plans_exhausted then). Returns the last estimate, with the plan's `predicted` and `attempts`.
//   plan_for(tolerance) -> Plan (with a `predicted` member)
//   same(const Plan&, const Plan&) -> bool: the plans bake the same bytes
//   bake(const Plan&): bakes the output
//   measure(int samples) -> ErrorEstimate: measures what `bake` made
template <typename PlanFor, typename Same, typename Bake, typename Measure>
ErrorEstimate BakeForBudget(double budget, PlanFor plan_for, Same same, Bake bake,
                            Measure measure) {
  double tolerance = budget;
  auto plan = plan_for(tolerance);
  for (int attempt = 1;; ++attempt) {
    bake(plan);
    ErrorEstimate e = measure(kErrorSamples);
    if (e.value && *e.value > budget) e = measure(kBudgetRecheckSamples);
    e.predicted = plan.predicted;
    e.attempts = attempt;
    if (!e.value || *e.value <= budget) return e;
    tolerance /= 4.0;
    auto next = plan_for(tolerance);
    if (attempt == kBudgetAttempts || same(plan, next)) {
      e.plans_exhausted = true;
      return e;
    }
    plan = next;
  }
}

}  // namespace probebake::engine
