// The plants' one step rule (gjmctl.integrator, docs/theory.md#step-control): how the
// RKMK4 steps of a hold interval are chosen, fixed or error-controlled. The Python
// plants (gjmctl.integrator.integrate_interval) and the compiled ones run the same
// rule in the same arithmetic, so that both routes accept and reject the same steps.
//
// Error-controlled: each try splits the rest of the interval into equal steps no
// longer than min(proposal, max_step) and takes the first; it is accepted when its
// local error estimate (the embedded third-order solution of plant_rk4.cpp) is at
// most the tolerance, or not finite (the state has stopped being finite, which the
// divergence check reports); the next proposal is h·min(5, max(0.2, 0.9 ε^(−1/4))),
// ε the estimate over the tolerance. Where a step below smallest_step × max_step would
// be needed (a motion that has left any tolerance behind: a torque of 1e13 N·m, rates
// on their way to the divergence check), the rule gives up on the interval: its rest
// in equal steps no longer than max_step, whatever their estimates, counted in
// StepCount::gave_up; the divergence check and the conservation monitor judge the result.

#pragma once

#include <algorithm>
#include <cmath>

namespace gjmctl {

/// How a plant's RKMK4 steps are chosen (gjmctl.integrator.StepControl).
struct StepControl {
  double max_step = 0.0;   ///< h_max [s]: the fixed steps' bound, the adaptive steps' ceiling
  double tolerance = 0.0;  ///< bound on each coordinate's local error estimate [SI units]
  bool adaptive = false;   ///< error-controlled; false: equal steps no longer than max_step
};

/// The running state of the rule over a run (gjmctl.integrator.StepCount).
struct StepCount {
  double proposal = 0.0;  ///< the next interval's first step [s]
  long accepted = 0;      ///< steps accepted
  long rejected = 0;      ///< steps rejected (tried again shorter)
  long gave_up = 0;       ///< intervals finished in fixed steps (the step fell to its floor)
};

constexpr double step_growth = 5.0, step_shrink = 0.2, step_safety = 0.9;
constexpr double smallest_step = 1e-7;  ///< the floor, a fraction of max_step

/// How many equal steps, none longer than ``longest`` [s], make up ``duration`` [s].
inline int equal_steps(double duration, double longest) {
  return std::max(1, static_cast<int>(std::ceil(duration / longest - 1e-9)));
}

/// The step after one of ``step`` [s] whose error estimate is ``ratio`` × the tolerance.
inline double next_step(double step, double ratio) {
  if (ratio <= 0.0) return step_growth * step;
  return step * std::min(step_growth, std::max(step_shrink, step_safety * std::pow(ratio, -0.25)));
}

/// Error-controlled steps over one hold interval of ``duration`` [s]. ``attempt(h)``
/// makes a candidate step of h from the current state and returns its error estimate;
/// ``accept(time)`` makes the candidate the current state (``time`` from the interval's
/// start [s]). ``count`` carries the proposal in and out and counts the steps.
template <class Attempt, class Accept>
void step_interval(double duration, const StepControl& control, StepCount& count,
                   Attempt&& attempt, Accept&& accept) {
  double remaining = duration;
  while (true) {
    const int pieces = equal_steps(remaining, std::min(count.proposal, control.max_step));
    const double step = remaining / pieces;
    if (step < smallest_step * control.max_step) {  // the rest in fixed steps (header)
      ++count.gave_up;
      const int rest = equal_steps(remaining, control.max_step);
      const double fixed = remaining / rest;
      for (int i = 0; i < rest; ++i) {
        attempt(fixed);
        ++count.accepted;
        remaining = remaining - fixed;
        accept(duration - remaining);
      }
      count.proposal = control.max_step;
      return;
    }
    const double ratio = attempt(step) / control.tolerance;
    if (ratio <= 1.0 || !std::isfinite(ratio)) {
      ++count.accepted;
      remaining = remaining - step;
      count.proposal = std::isfinite(ratio) ? next_step(step, ratio) : step;
      accept(duration - remaining);
      if (pieces == 1) return;
    } else {
      ++count.rejected;
      count.proposal = next_step(step, ratio);
    }
  }
}

}  // namespace gjmctl
