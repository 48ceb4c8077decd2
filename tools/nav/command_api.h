// The commands as functions, for callers other than main() (the Python module): each command's
// options parsed from an argument list by the command's own option definitions (so a bad value
// gives the command line's message), its work returning the results in memory, and its files.
// The command functions of commands.cc are these three steps in a row.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "closed_form_options.h"
#include "command.h"
#include "nav/closed_form/pipeline.h"
#include "nav/io/assembly/load.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/comparison.h"
#include "nav/pipeline/optimise_pipeline.h"

namespace nav::cli {

// The inputs every command that opens a circles recording and a drive shares.
struct RecordingInputs {
  std::vector<std::string> calibration_logs;  // circles recording (files of one recording)
  std::string calibration_file;         // or calibration.cfg of an earlier nav run ("" = none)
  std::vector<std::string> drive_logs;  // the drive (files of one recording)
  std::string out_dir;                  // "" = no files
  LoadOptions load;
  RoleSegments segments;
};

// --- nav closed-form ---
struct ClosedFormCommand {
  RecordingInputs inputs;
  closed_form::ClosedFormOptions options;
  metrics::ClosedFormMetricsOptions metrics;
};
struct ClosedFormOutputs {
  closed_form::ClosedFormResult result;
  metrics::MetricsTable metrics;
};
// False when --help was given (the help is printed). Throws po::error or nav::Error.
bool ParseClosedFormCommand(const std::vector<std::string>& args, ClosedFormCommand* command);
// Loads, runs the pipeline and evaluates the metrics; loader and pipeline warnings go to `log`.
ClosedFormOutputs SolveClosedForm(const ClosedFormCommand& command, std::ostream& log);

// --- nav optimise ---
struct OptimiseCommand {
  RecordingInputs inputs;
  pipeline::OptimiseSettings settings;
};
bool ParseOptimiseCommand(const std::vector<std::string>& args, OptimiseCommand* command);
// Checks the settings, loads, runs pipeline::RunOptimisePipeline; loader warnings go to `log`.
pipeline::OptimiseResult SolveOptimise(const OptimiseCommand& command, std::ostream& log);
// The files of nav optimise in `out_dir` (created); the closing summary goes to `log`.
void WriteOptimiseFiles(const std::string& out_dir, const pipeline::OptimiseResult& result,
                        std::ostream& log);

// --- nav compare ---
struct CompareCommand {
  RecordingInputs inputs;
  std::string truth_file;  // "" = no truth rows
  bool markdown = false;
  closed_form::ClosedFormOptions closed_form;
  pipeline::CompareOptions compare;
  pipeline::OptimiseSettings settings;
};
struct CompareOutputs {
  closed_form::ClosedFormResult closed_form;
  pipeline::OptimiseResult optimised;
  pipeline::ComparisonTable table;
};
bool ParseCompareCommand(const std::vector<std::string>& args, CompareCommand* command);
CompareOutputs SolveCompare(const CompareCommand& command, std::ostream& log);
// comparison.csv, comparison.txt (and comparison.md with --markdown) in `out_dir` (created).
void WriteCompareFiles(const std::string& out_dir, const pipeline::ComparisonTable& table,
                       bool markdown);

// The JSON `nav inspect --json` prints for one recording (`drive` assembled from `contents`).
std::string InspectJson(const LogContents& contents, const Drive& drive);

}  // namespace nav::cli
