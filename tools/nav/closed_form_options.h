// The command-line / config-file options of the closed-form pipeline and its metrics, shared by
// `nav closed-form` and `nav compare` (defined in cmd_closed_form.cc).
#pragma once

#include <string>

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

}  // namespace nav::cli
