// The metrics table of a closed-form run (nav closed-form prints and writes it), and the
// closed-form dead reckoning as an OutageEstimator.
#pragma once

#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/metrics.h"

namespace nav::metrics {

// One figure: group ("heading", "speed", ...), metric name, the estimate it is about, value, unit.
struct MetricsRow {
  std::string group;
  std::string metric;
  std::string estimate;
  double value = kNaN;
  std::string unit;
};

struct MetricsTable {
  std::vector<MetricsRow> rows;
  void Add(const std::string& group, const std::string& metric, const std::string& estimate,
           double value, const std::string& unit) {
    rows.push_back({group, metric, estimate, value, unit});
  }
  // NaN when absent.
  double Get(const std::string& group, const std::string& metric,
             const std::string& estimate) const;
  // metrics.csv: metrics::WriteMetricsCsv (closed_form_output.h).
  std::string ToText() const;  // aligned columns for people
};

struct ClosedFormMetricsOptions {
  HeadingOptions heading;
  DriftOptions drift;
  OutageOptions outage;
};

// Dead reckoning through a GPS outage: from the last fix before the outage, the closed-form
// track's increments rotated by the alignment rotation phi:
//   p(t) = g(t_a) + R(phi) (d(t) - d(t_a)),  t_a = last fix before the outage.
// The result must outlive the estimator.
OutageEstimator DeadReckoningOutageEstimator(const closed_form::ClosedFormResult& result);

MetricsTable EvaluateClosedForm(const closed_form::ClosedFormResult& result,
                                const ClosedFormMetricsOptions& options);

// The estimated constants (name, value, unit) of a run, for constants.csv.
std::vector<MetricsRow> ClosedFormConstants(const closed_form::ClosedFormResult& result);

}  // namespace nav::metrics
