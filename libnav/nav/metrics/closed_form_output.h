// The files `nav closed-form` writes (their definitions: nav/output/output_files.cc, for people
// docs/formats/outputs.md): one CSV per step with its intermediate series (the report's figures
// 1-11), the constants, the metrics table, the warnings and the dead-reckoning trajectory in TUM
// format.
#pragma once

#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::metrics {

// Writes into `dir` (created if needed); returns the paths written. Throws nav::Error naming the
// file when one cannot be written. The files are written on `threads` threads (1 or 2; 0: the
// hardware's, capped at 2), each file whole by one thread: the files do not depend on it.
std::vector<std::string> WriteClosedFormFiles(const closed_form::ClosedFormResult& result,
                                              const MetricsTable& metrics, const std::string& dir,
                                              int threads = 1);

// metrics.csv (group,metric,estimate,value,unit) into `dir`.
void WriteMetricsCsv(const MetricsTable& metrics, const std::string& dir);

}  // namespace nav::metrics
