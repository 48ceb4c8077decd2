// The GPS-outage metric's estimator for the optimised side of the comparison (comparison.h,
// gps_outage/* rows; docs/metrics.md): the joint smoother of an optimise run re-solved with the GPS
// withheld inside each outage, the solves grouped and cached.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <string>

#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/optimise_pipeline.h"

namespace nav::pipeline {

// The joint smoother of an optimise run with GPS withheld inside each outage: the GPS-outage
// metric's estimator. Outages of one duration placed by metrics::OutageErrors (every spacing_s
// from margin_s after `first_fix_s`) are solved in groups: the windows of a group are at least
// duration + gap_s apart (60 s) and one Ceres solve withholds the GPS in all of them, so each
// answer uses no GPS inside its own window and has gap_s of GPS on either side before the next
// withheld one. Every group of every duration of `options` is solved on the first call,
// `threads` solves at a time (the answers do not depend on it), each warm-started from the
// all-GPS solve with the whole problem free: no part of an answer is held at a solution that saw
// its window's fixes. With a finite free_margin_s each solve is a reduced problem instead
// (solvers::JointSmootherOptions::solve.free_windows): only the windows and free_margin_s either
// side free, the rest of the trajectory and the globals held at the all-GPS solve. `log` (optional)
// counts the solves and receives a line per solve (in group order). `optimised` and `log` must
// outlive the estimator.
struct OutageSolveLog {
  std::size_t solves = 0;
  std::function<void(const std::string&)> line;  // may be empty
};
// A margin for the reduced re-solves (see JointOutageEstimator). Not the default: the trajectory
// held outside the margin comes from the all-GPS solve, which saw the withheld fixes, and their
// information leaks into the window (outage errors lower than the full re-solve's; the measured
// gap is in docs/benchmarks.md). The default re-solves the whole problem.
constexpr double kOutageFreeMarginS = 20.0;
constexpr double kOutageWholeProblem = std::numeric_limits<double>::infinity();
struct OutageSolveSettings {
  double free_margin_s = kOutageWholeProblem;
  int threads = 1;                  // grouped solves run at once
  double gap_s = 60.0;              // GPS kept between two windows of a group at least [s]
  double function_tolerance = 0.0;  // > 0: Ceres' relative cost tolerance of the re-solves;
                                    // 0: the all-GPS solve's (JointSmootherOptions::solve.settings)
};
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log,
                                              const OutageSolveSettings& settings);
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log = nullptr,
                                              double free_margin_s = kOutageWholeProblem);

}  // namespace nav::pipeline
