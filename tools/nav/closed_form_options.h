// The command-line / config-file options of the closed-form pipeline and its metrics: the one
// definition `nav closed-form`, `nav compare`, `nav run` and `nav sweep` (its parameter keys) all
// use, so an option name means the same thing everywhere (defined in cmd_closed_form.cc).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "command.h"
#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::cli {

// The names given on the command line / config file for the enum options.
struct ClosedFormChoices {
  std::string angle_rule = "asin";
  std::string initial_yaw = "magnetometer";
  std::string cf_mode = "report";
  std::string pitch_source = "auto";
  std::string offset_source = "stationary";
  std::string alignment = "estimated";
  std::string dr_yaw = "complementary";
};

po::options_description ClosedFormOptionsDescription(closed_form::ClosedFormOptions& options,
                                                     ClosedFormChoices& choices,
                                                     metrics::ClosedFormMetricsOptions& metrics);
// The enum options from their names; throws nav::Error naming the option on an unknown value.
void FinishClosedFormOptions(const ClosedFormChoices& choices,
                             closed_form::ClosedFormOptions& options);

// By key (without the leading --), for commands that set the options by name (nav sweep):
// true when `key` is one of the options above.
bool IsClosedFormParameter(const std::string& key);
// Starts from the defaults and applies key = value pairs in order, exactly as `nav closed-form
// --key=value ...` would. Throws nav::Error or po::error for an unknown key or a bad value.
void ApplyClosedFormParameters(const std::vector<std::pair<std::string, std::string>>& values,
                               closed_form::ClosedFormOptions* options,
                               metrics::ClosedFormMetricsOptions* metric_options);

}  // namespace nav::cli
