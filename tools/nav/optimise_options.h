// The command-line / config-file options of the Ceres problems, shared by `nav optimise` and
// `nav compare` (defined in cmd_optimise.cc).
#pragma once

#include "command.h"
#include "nav/pipeline/optimise_pipeline.h"

namespace nav::cli {

po::options_description OptimiseSettingsDescription(pipeline::OptimiseSettings& settings);

}  // namespace nav::cli
