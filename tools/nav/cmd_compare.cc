// `nav compare [--calibration CIRCLES] --drive DRIVE [--truth NAME.truth.csv] --out DIR`: the
// closed-form pipeline (nav closed-form) and the Ceres problems (nav optimise) on the same
// recordings, side by side on the metrics of docs/metrics.md, and against the simulator's truth
// when given (nav::solvers::CompareClosedFormAndOptimised, docs/solvers/compare.md "nav compare").
// Without --calibration both sides calibrate the magnetometer from the drive itself (the
// closed form fits the drive's samples as if they were circles; the optimised side refines its
// fit in the joint smoother), and the magnetometer/circles_* rows are then on the drive.
// Writes comparison.csv and comparison.txt (and comparison.md with --markdown) and prints the
// table.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "closed_form_options.h"
#include "command.h"
#include "nav/core/error.h"
#include "nav/io/assembly/load.h"
#include "nav/sim/truth_io.h"
#include "nav/solvers/comparison.h"
#include "optimise_options.h"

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

int RunCompare(const std::vector<std::string>& args) {
  std::vector<std::string> calibration_logs, drive_logs;
  std::string out_dir, truth_file, mounting;
  bool markdown = false;
  LoadOptions load;
  RoleSegments segments;
  closed_form::ClosedFormOptions closed_options;
  ClosedFormChoices choices;
  solvers::CompareOptions compare;
  solvers::OptimiseSettings settings;

  po::options_description io("Input and output");
  io.add_options()("calibration", po::value(&calibration_logs)->composing(),
                   "circles recording (files of one recording); without it the magnetometer is "
                   "calibrated from the drive alone")("drive", po::value(&drive_logs)->composing(),
                                                      "driving recording (files of one recording)")(
      "truth", po::value(&truth_file),
      "the simulator's ground truth of the drive (NAME.truth.csv): adds the truth/* rows")(
      "out", po::value(&out_dir)->required(), "output folder")(
      "markdown", po::bool_switch(&markdown), "also write comparison.md (a markdown table)")(
      "outage-metric", po::value(&compare.outages)->default_value(true),
      "evaluate GPS outages (joint solves, one per group of outage placements) [bool]");
  po::options_description all;
  all.add(io)
      .add(LoadOptionsDescription(load, mounting))
      .add(RoleSegmentsDescription(segments))
      .add(ClosedFormOptionsDescription(closed_options, choices, compare.metrics))
      .add(OptimiseSettingsDescription(settings));
  po::variables_map values;
  if (!ParseCommandLine("compare", "[--calibration CIRCLES] --drive DRIVE [--truth FILE] --out DIR",
                        args, all, po::positional_options_description(), values)) {
    return 0;
  }
  FinishLoadOptions(mounting, load);
  FinishClosedFormOptions(choices, closed_options);
  closed_options.min_imu_rate_hz = load.min_imu_rate_hz;
  solvers::CheckOptimiseSettings(settings);
  if (drive_logs.empty()) throw Error("nav compare needs --drive (see nav compare --help)");
  const bool has_circles = !calibration_logs.empty();
  sim::Truth truth;
  if (!truth_file.empty()) truth = sim::ReadTruthCsv(truth_file);

  const Drive circles =
      has_circles ? LoadDrive(calibration_logs, WithSegment(load, segments.calibration)) : Drive();
  const Drive drive = LoadDrive(drive_logs, WithSegment(load, segments.drive));
  if (has_circles) PrintWarnings("calibration log", circles.metadata.warnings);
  PrintWarnings("drive log", drive.metadata.warnings);
  RequireDriveImu(drive, drive_logs, "compare",
                  "at least 2 (the closed form and the Ceres problems integrate the drive's IMU)");
  if (!has_circles) {
    std::cout << "no --calibration: the magnetometer is calibrated from the drive alone (closed "
                 "form: its samples fitted as circles; optimised: refined in the joint smoother)\n";
  }
  closed_form::ClosedFormResult closed;
  closed_form::ClosedFormPipeline(closed_options)
      .Run(has_circles ? &circles : &drive, drive, &closed);
  for (const Warning& w : closed.warnings) {
    std::cout << "warning (closed-form) " << w.code << ": " << w.message << "\n";
  }
  const solvers::OptimiseResult optimised =
      has_circles ? solvers::RunOptimisePipeline(circles, drive, settings)
                  : solvers::RunOptimisePipeline(drive, settings);
  for (const Warning& w : optimised.warnings) {
    std::cout << "warning (optimised) " << w.code << ": " << w.message << "\n";
  }
  const solvers::ComparisonTable table = solvers::CompareClosedFormAndOptimised(
      closed, optimised, compare, truth_file.empty() ? nullptr : &truth);

  std::filesystem::create_directories(out_dir);
  WriteText(out_dir, "comparison.csv", table.ToCsv());
  WriteText(out_dir, "comparison.txt", table.ToText());
  if (markdown) WriteText(out_dir, "comparison.md", table.ToMarkdown());
  std::cout << table.ToText() << "\nwritten to " << out_dir << "\n";
  return 0;
}

}  // namespace nav::cli
