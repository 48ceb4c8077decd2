// Closed-form (nav/closed_form, the report's pipeline) against optimised (the Ceres problems of
// optimise_pipeline.h) on the same circles and drive, on the metrics of nav/metrics
// (docs/metrics.md), side by side; and both against the simulator's truth when given.
// `nav compare` prints and writes this table (docs/solvers.md, "nav compare").
#pragma once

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
  bool outages = true;  // the GPS-outage metric (one joint solve per outage placement)
};

// The rows (docs/solvers.md lists them):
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
// metric's estimator (one solve per call). The result must outlive the estimator.
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised);

}  // namespace nav::solvers
