// Closed-form (nav/closed_form, the report's pipeline) against optimised (the Ceres problems of
// optimise_pipeline.h) on the same circles and drive, on the metrics of nav/metrics
// (docs/metrics.md), side by side; and both against the simulator's truth when given.
// `nav compare` prints and writes this table (docs/solvers/compare.md, "nav compare").
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/optimise_pipeline.h"

namespace nav::solvers {

// One figure for both estimators (NaN where one has none).
struct ComparisonRow {
  std::string group;
  std::string metric;
  std::string unit;
  double closed_form = kNaN;
  double optimised = kNaN;
};

struct ComparisonTable {
  std::vector<ComparisonRow> rows;
  void Add(const std::string& group, const std::string& metric, const std::string& unit,
           double closed_form, double optimised) {
    rows.push_back({group, metric, unit, closed_form, optimised});
  }
  const ComparisonRow* Find(const std::string& group, const std::string& metric) const;
  std::string ToCsv() const;       // header "group,metric,unit,closed_form,optimised"
  std::string ToText() const;      // aligned columns for people
  std::string ToMarkdown() const;  // a GitHub table
};

struct CompareOptions {
  metrics::ClosedFormMetricsOptions metrics;  // heading, drift and outage options of both
  bool outages = true;  // the GPS-outage metric (grouped joint solves, JointOutageEstimator)
};

// The rows (docs/solvers/compare.md lists them):
//   heading/{mag,fused,full}_{rms,p95}: against the GPS course (constant offset removed):
//     calibrated magnetometer (closed-form calibration | Ceres calibration), gyro + magnetometer
//     (complementary filter | yaw smoother), the yaw dead reckoning uses (closed-form | joint),
//   speed/{rmse,mean_error} (forward velocity | speed + bias problem), speed/rmse_joint,
//   dead_reckoning/*: GPS-free from the end of the closed-form alignment stretch (aligned dead
//     reckoning | joint smoother with GPS withheld from there on),
//   gps_outage/*: (closed-form dead reckoning | joint smoother with the outage withheld),
//   magnetometer/*: circles CV of |m_h| and heading RMS against the integrated gyro,
//   constant/*: hard iron, x_c (closed-form mean | Ceres), x_c 95 % interval.
// With a truth (the drive's, sim::ReadTruthCsv): truth/* errors of hard iron (also as % of the
// field), soft-iron axis ratio, x_c, heading (per source; for the magnetometer also the
// calibration's share and outside the disturbance bursts), speed, accelerometer bias and position
// (docs/metrics.md, "Against ground truth").
ComparisonTable CompareClosedFormAndOptimised(const closed_form::ClosedFormResult& closed,
                                              const OptimiseResult& optimised,
                                              const CompareOptions& options,
                                              const sim::Truth* truth = nullptr);

// The joint smoother of an optimise run with GPS withheld inside each outage: the GPS-outage
// metric's estimator. Outages of one duration placed by metrics::OutageErrors (every spacing_s
// from margin_s after `first_fix_s`) are solved in groups: the windows of a group are at least
// duration + 60 s apart and one Ceres solve withholds the GPS in all of them, so each answer
// uses no GPS inside its own window and has a minute of GPS on either side before the next
// withheld one. The outage asked for is always withheld. Results are cached per group; `log`
// (optional) counts the solves and receives a line per solve. `optimised` and `log` must outlive
// the estimator.
struct OutageSolveLog {
  std::size_t solves = 0;
  std::function<void(const std::string&)> line;  // may be empty
};
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log = nullptr);

}  // namespace nav::solvers
