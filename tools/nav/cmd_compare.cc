// `nav compare [--calibration CIRCLES] --drive DRIVE [--truth NAME.truth.csv] --out DIR`: the
// closed-form pipeline (nav closed-form) and the Ceres problems (nav optimise) on the same
// recordings, side by side on the metrics of docs/metrics.md, and against the simulator's truth
// when given (nav::pipeline::CompareClosedFormAndOptimised, docs/solvers/compare.md "nav compare").
// Without --calibration both sides calibrate the magnetometer from the drive itself (the
// closed form fits the drive's samples as if they were circles; the optimised side refines its
// fit in the joint smoother), and the magnetometer/circles_* rows are then on the drive.
// Writes comparison.csv (the schema nav run's has: its estimate names, onboard and best columns
// stay empty here), comparison.txt (and comparison.md with --markdown) and prints the table.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "closed_form_options.h"
#include "command.h"
#include "command_api.h"
#include "nav/core/error.h"
#include "nav/io/assembly/load.h"
#include "nav/output/table_writer.h"
#include "nav/pipeline/comparison.h"
#include "nav/sim/truth_io.h"
#include "optimise_options.h"
#include "optimised_files.h"
#include "run_pipeline.h"

namespace nav::cli {

namespace {

void WriteText(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot open for writing");
  out << text;
  if (!out) throw FileError(path, "write failed");
}

}  // namespace

bool ParseCompareCommand(const std::vector<std::string>& args, CompareCommand* command) {
  RecordingInputs& in = command->inputs;
  std::string mounting;
  ClosedFormChoices choices;
  po::options_description io("Input and output");
  io.add_options()("calibration", po::value(&in.calibration_logs)->composing(),
                   "circles recording (files of one recording); without it the magnetometer is "
                   "calibrated from the drive alone")(
      "calibration-file", po::value(&in.calibration_file),
      "calibration.cfg of an earlier nav run (another drive of the car): its calibrations and "
      "learned constants instead of --calibration")("drive", po::value(&in.drive_logs)->composing(),
                                                    "driving recording (files of one recording)")(
      "truth", po::value(&command->truth_file),
      "the simulator's ground truth of the drive (NAME.truth.csv): adds the truth/* rows")(
      "out", po::value(&in.out_dir), "output folder")(
      "markdown", po::bool_switch(&command->markdown),
      "also write comparison.md (a markdown table)")(
      "outage-metric", po::value(&command->compare.outages)->default_value(true),
      "evaluate GPS outages (joint solves, one per group of outage placements) [bool]")(
      "holdout", po::value(&command->compare.holdout)->default_value(true),
      "the held-out rows: learn on the drive's first part, withhold its GPS after the split, "
      "judge against it (one closed-form run and one joint solve more) [bool]")(
      "holdout-split", po::value(&command->compare.holdout_split)->default_value(0.5),
      "the learning part, as a fraction of the drive's duration, strictly between 0 and 1");
  po::options_description all;
  all.add(io)
      .add(LoadOptionsDescription(in.load, mounting))
      .add(RoleSegmentsDescription(in.segments))
      .add(ClosedFormOptionsDescription(command->closed_form, choices, command->compare.metrics))
      .add(OptimiseSettingsDescription(command->settings));
  po::variables_map values;
  if (!ParseCommandLine("compare",
                        "[--calibration CIRCLES | --calibration-file FILE] --drive DRIVE [--truth "
                        "FILE] --out DIR",
                        args, all, po::positional_options_description(), values)) {
    return false;
  }
  FinishLoadOptions(mounting, in.load);
  FinishClosedFormOptions(choices, command->closed_form);
  command->closed_form.min_imu_rate_hz = in.load.min_imu_rate_hz;
  pipeline::CheckOptimiseSettings(command->settings);
  if (command->compare.holdout) pipeline::CheckHoldoutSplit(command->compare.holdout_split);
  RequireOneCalibrationSource(in.calibration_logs, in.calibration_file);
  return true;
}

CompareOutputs SolveCompare(const CompareCommand& command, std::ostream& log) {
  const RecordingInputs& in = command.inputs;
  if (in.drive_logs.empty()) throw Error("nav compare needs --drive (see nav compare --help)");
  const bool has_circles = !in.calibration_logs.empty();
  const bool has_file = !in.calibration_file.empty();
  const SavedCalibration saved =
      has_file ? ReadCalibrationFile(in.calibration_file) : SavedCalibration();
  closed_form::ClosedFormOptions closed_options = command.closed_form;
  if (has_file) closed_options.given_calibration = saved.closed_form;
  sim::Truth truth;
  if (!command.truth_file.empty()) truth = sim::ReadTruthCsv(command.truth_file);

  const Drive circles =
      has_circles ? LoadDrive(in.calibration_logs, WithSegment(in.load, in.segments.calibration))
                  : Drive();
  const Drive drive = LoadDrive(in.drive_logs, WithSegment(in.load, in.segments.drive));
  if (has_circles) PrintWarnings(log, "calibration log", circles.metadata.warnings);
  PrintWarnings(log, "drive log", drive.metadata.warnings);
  RequireDriveImu(drive, in.drive_logs, "compare",
                  "at least 2 (the closed form and the Ceres problems integrate the drive's IMU)");
  if (!has_circles && !has_file) {
    log << "no --calibration: the magnetometer is calibrated from the drive alone (closed "
           "form: its samples fitted as circles; optimised: refined in the joint smoother)\n";
  }
  CompareOutputs outputs;
  const closed_form::ClosedFormPipeline pipeline(closed_options);
  // The closed form's calibration: the circles', the file's (no circles) or the drive's own.
  const Drive* calibration_source = has_circles ? &circles : has_file ? nullptr : &drive;
  pipeline.Run(calibration_source, drive, &outputs.closed_form);
  PrintWarnings(log, "closed-form", outputs.closed_form.warnings);
  outputs.optimised = has_circles ? pipeline::RunOptimisePipeline(circles, drive, command.settings)
                      : has_file  ? RunWithCalibrationFile(saved, drive, command.settings)
                                  : pipeline::RunOptimisePipeline(drive, command.settings);
  PrintWarnings(log, "optimised", outputs.optimised.warnings);
  const sim::Truth* truth_or_null = command.truth_file.empty() ? nullptr : &truth;
  outputs.table = pipeline::CompareClosedFormAndOptimised(outputs.closed_form, outputs.optimised,
                                                          command.compare, truth_or_null);
  if (command.compare.holdout) {
    const double split_s =
        pipeline::HoldoutSplitTime(outputs.closed_form.imu.t_s, command.compare.holdout_split);
    const closed_form::ClosedFormResult learning =
        pipeline::HoldoutClosedForm(pipeline, calibration_source, drive, split_s);
    const pipeline::HoldoutResult holdout =
        pipeline::EvaluateHoldout(outputs.closed_form, learning, outputs.optimised, split_s,
                                  command.compare.metrics, truth_or_null);
    outputs.table.rows.insert(outputs.table.rows.end(), holdout.table.rows.begin(),
                              holdout.table.rows.end());
  }
  return outputs;
}

void WriteCompareFiles(const std::string& out_dir, const pipeline::ComparisonTable& table,
                       bool markdown) {
  output::MakeFolder(out_dir);
  std::vector<ComparisonLine> lines;
  for (const pipeline::ComparisonRow& r : table.rows) {
    lines.push_back({r.group, r.metric, r.unit, "", r.closed_form, "", r.optimised, kNaN, ""});
  }
  WriteComparisonCsv(out_dir, lines);
  WriteText(out_dir, "comparison.txt", table.ToText());
  if (markdown) WriteText(out_dir, "comparison.md", table.ToMarkdown());
}

int RunCompare(const std::vector<std::string>& args) {
  CompareCommand command;
  if (!ParseCompareCommand(args, &command)) return 0;
  const std::string& out_dir = command.inputs.out_dir;
  if (out_dir.empty()) throw po::error("the option '--out' is required but missing");
  const CompareOutputs outputs = SolveCompare(command, std::cout);
  WriteCompareFiles(out_dir, outputs.table, command.markdown);
  std::cout << outputs.table.ToText() << "\nwritten to " << out_dir << "\n";
  return 0;
}

}  // namespace nav::cli
