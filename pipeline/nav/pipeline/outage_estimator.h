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
// duration + 60 s apart and one Ceres solve withholds the GPS in all of them, so each answer
// uses no GPS inside its own window and has a minute of GPS on either side before the next
// withheld one. The outage asked for is always withheld. Each solve is a reduced problem
// (solvers::JointSmootherOptions::solve.free_windows): only the windows and free_margin_s either
// side free, the rest of the trajectory and the globals held at the all-GPS solve it is
// warm-started from (infinite margin: the whole problem free). Results are cached per group; `log`
// (optional) counts the solves and receives a line per solve. `optimised` and `log` must outlive
// the estimator.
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
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log = nullptr,
                                              double free_margin_s = kOutageWholeProblem);

}  // namespace nav::pipeline
