// The parameters of `nav closed-form` by their command-line keys (cf-cutoff, vibration-threshold,
// stationary-window, ...), for other commands that set them by name (nav sweep). One option
// description serves both, so a key means the same thing everywhere.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::cli {

// True when `key` (without the leading --) is a pipeline or metrics option of nav closed-form.
bool IsClosedFormParameter(const std::string& key);

// Starts from the defaults and applies key = value pairs in order, exactly as `nav closed-form
// --key=value ...` would. Throws nav::Error or po::error for an unknown key or a bad value.
void ApplyClosedFormParameters(const std::vector<std::pair<std::string, std::string>>& values,
                               closed_form::ClosedFormOptions* options,
                               metrics::ClosedFormMetricsOptions* metric_options);

}  // namespace nav::cli
