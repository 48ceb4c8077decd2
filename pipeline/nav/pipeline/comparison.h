// Closed-form (nav/closed_form, the report's pipeline) against optimised (the Ceres problems of
// optimise_pipeline.h) on the same circles and drive, on the metrics of nav/metrics
// (docs/metrics.md), side by side; and both against the simulator's truth when given.
// `nav compare` prints this table (docs/solvers/compare.md, "nav compare") and writes it
// (comparison.csv, by the tools' export layer; ToText and ToMarkdown only format it).
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/simulator.h"

namespace nav::pipeline {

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
  std::string ToText() const;      // aligned columns for people
  std::string ToMarkdown() const;  // a GitHub table
};

struct CompareOptions {
  metrics::ClosedFormMetricsOptions metrics;  // heading, drift and outage options of both
  bool outages = true;  // the GPS-outage metric (grouped joint solves, JointOutageEstimator)
  // The held-out metric (EvaluateHoldout): learned on this fraction of the drive's duration,
  // judged against the GPS after it; the caller runs the closed form on the learning part.
  bool holdout = true;
  double holdout_split = 0.5;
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

}  // namespace nav::pipeline
