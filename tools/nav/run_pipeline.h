// `nav run` as a library: load -> closed-form pipeline -> Ceres problems -> comparison on the
// metrics -> exports -> figures -> report.html (docs/usage.md). Every step reuses the library's
// own functions (LoadDrive, ClosedFormPipeline, EvaluateClosedForm, WriteClosedFormFiles,
// pipeline::RunOptimisePipeline and pipeline::CompareClosedFormAndOptimised, as nav closed-form,
// nav optimise and nav compare do); this file only wires them, times them and writes what they
// give.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "command.h"
#include "nav/closed_form/pipeline.h"
#include "nav/io/assembly/load.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/optimise_pipeline.h"

namespace nav::cli {

namespace run {
struct RunData;  // run_internal.h
}

struct RunOptions {
  std::vector<std::string> calibration_logs;  // circles recording (several files of one)
  std::string calibration_file;               // or a calibration written by an earlier run
  std::vector<std::string> drive_logs;
  std::string out_dir = "nav-run";
  LoadOptions load;
  RoleSegments segments;  // --calibration-segment / --drive-segment over load.segment
  closed_form::ClosedFormOptions closed_form;
  metrics::ClosedFormMetricsOptions metrics;
  pipeline::OptimiseSettings optimise;  // the options of nav optimise (optimise_options.h)
  bool outage_solves = true;            // GPS-outage metric of the joint smoother (re-solves)
  // The held-out rows (pipeline::EvaluateHoldout): learned on this fraction of the drive's
  // duration, GPS withheld after it (one closed-form run and one joint solve more).
  bool holdout = true;
  double holdout_split = 0.5;
  bool figures = true;
  std::string python;  // interpreter for tools/plot/nav_plot.py ("": the first with matplotlib)
  std::string plot_script;      // "" = found next to the executable / in the share folder
  std::string executable_path;  // argv[0]-like path used to find the plot script
  int verbosity = 1;            // 0 quiet, 1 stages, 2 every solver iteration
  // name = value of every option as used, for the report (filled by the command).
  std::vector<std::pair<std::string, std::string>> parameters;
};

// Runs everything and writes into options.out_dir (built in a temporary sibling folder and
// renamed at the end, so an interrupted or failed run never leaves a complete-looking folder).
// Progress lines go to `log`. Throws nav::Error with a message for users (what is missing and
// what to do) when an input cannot be used. With `results`, everything the files were made of is
// moved there (its `options` pointer is reset).
void RunPipeline(const RunOptions& options, std::ostream& log, run::RunData* results = nullptr);

// nav run's options from an argument list, as on its command line (the embedded default data
// when no input is given). False when --help was given. Throws po::error or nav::Error.
bool ParseRunCommand(const std::vector<std::string>& args, RunOptions* options);

// The calibration file (`calibration.cfg`): key = value lines `nav run --calibration-file`
// reads back. Throws nav::Error naming the file and line for a bad or missing key.
struct SavedCalibration {
  closed_form::MagCalibration closed_form;
  double hard_iron_x_tesla = 0.0, hard_iron_y_tesla = 0.0;  // optimised 2D fit: c
  double w11 = 1.0, w12 = 0.0, w22 = 1.0;                   // W (symmetric)
  double field_tesla = 0.0;                                 // F
  double heading_offset_rad = 0.0;                          // joint smoother's h
  double lever_arm_m = 0.0;
  // Every constant the joint smoother learned (optional keys "joint-*": NaN when absent, e.g. in
  // a file of an older nav run), for navigating another drive of the car.
  pipeline::LearnedConstants joint;
};
void WriteCalibrationFile(const std::string& path, const SavedCalibration& calibration);
SavedCalibration ReadCalibrationFile(const std::string& path);
// The optimised chain (pipeline::RunOptimisePipeline) on a drive with a calibration file's
// magnetometer calibration (no circles) and its learned constants (given_constants).
solvers::MagCalibration2d FromSaved(const SavedCalibration& saved);
pipeline::OptimiseResult RunWithCalibrationFile(const SavedCalibration& saved, const Drive& drive,
                                                pipeline::OptimiseSettings settings);

}  // namespace nav::cli
