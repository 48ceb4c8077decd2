// The files `nav closed-form` writes (docs/closed-form.md lists every column and unit): one CSV per
// step with its intermediate series (the report's figures 1-11), the constants, the metrics
// table, the warnings and the dead-reckoning trajectory in TUM format.
#pragma once

#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::metrics {

// Writes into `dir` (created if needed); returns the paths written. Throws nav::Error naming the
// file when one cannot be written.
std::vector<std::string> WriteClosedFormFiles(const closed_form::ClosedFormResult& result,
                                              const MetricsTable& metrics, const std::string& dir);

// A CSV of parallel columns: header names, then one row per index (NaN written as "nan").
void WriteColumnsCsv(const std::string& path, const std::vector<std::string>& names,
                     const std::vector<const std::vector<double>*>& columns);

}  // namespace nav::metrics
