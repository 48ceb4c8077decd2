// `nav run`: the whole analysis of a drive as one command (docs/usage.md): load, closed-form
// pipeline, Ceres problems, comparison, exports, figures and report.html. Without inputs it runs
// on the embedded default data (datasets/default/circles.bag + drive.bag) into ./nav-run.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "closed_form_options.h"
#include "command.h"
#include "nav/core/error.h"
#include "optimise_options.h"
#include "run_pipeline.h"

namespace nav::cli {

namespace fs = std::filesystem;

namespace {

// datasets/default next to the executable's source tree or in <prefix>/share/nav.
std::string FindDefaultData() {
  std::error_code error;
  const fs::path exe = fs::canonical("/proc/self/exe", error);
  std::vector<fs::path> starts = {fs::current_path()};
  if (!error) starts.push_back(exe.parent_path());
  for (const fs::path& start : starts) {
    for (fs::path dir = start; !dir.empty(); dir = dir.parent_path()) {
      for (const fs::path& c :
           {dir / "datasets" / "default", dir / "share" / "nav" / "datasets" / "default"}) {
        if (fs::exists(c / "circles.bag", error) && fs::exists(c / "drive.bag", error)) {
          return c.string();
        }
      }
      if (dir == dir.root_path()) break;
    }
  }
  return "";
}

// The options only nav run has; the Ceres problems' own are nav optimise's (optimise_options.h).
po::options_description RunOnlyOptimiseDescription(RunOptions& o) {
  po::options_description d("GPS-outage evaluation");
  d.add_options()("outage-solves", po::value(&o.outage_solves)->default_value(o.outage_solves),
                  "evaluate the joint smoother on GPS outages (one re-solve per group of outages) "
                  "[bool]")(
      "holdout", po::value(&o.holdout)->default_value(o.holdout),
      "the held-out rows: learn on the drive's first part, withhold its GPS after the split, "
      "judge against it (one closed-form run and one joint solve more) [bool]")(
      "holdout-split", po::value(&o.holdout_split)->default_value(o.holdout_split),
      "the learning part, as a fraction of the drive's duration, strictly between 0 and 1");
  return d;
}

std::string AnyToString(const boost::any& value) {
  std::ostringstream s;
  if (const auto* text = boost::any_cast<std::string>(&value)) return *text;
  if (const auto* real = boost::any_cast<double>(&value)) return (s << *real, s.str());
  if (const auto* integer = boost::any_cast<int>(&value)) return (s << *integer, s.str());
  if (const auto* flag = boost::any_cast<bool>(&value)) return *flag ? "true" : "false";
  if (const auto* texts = boost::any_cast<std::vector<std::string>>(&value)) {
    for (const auto& x : *texts) s << (s.tellp() > 0 ? " " : "") << x;
    return s.str();
  }
  if (const auto* reals = boost::any_cast<std::vector<double>>(&value)) {
    for (double x : *reals) s << (s.tellp() > 0 ? " " : "") << x;
    return s.str();
  }
  return "(set)";
}

}  // namespace

bool ParseRunCommand(const std::vector<std::string>& args, RunOptions* options) {
  RunOptions& o = *options;
  std::string mounting;
  bool quiet = false, verbose = false;
  po::options_description io("Input and output");
  io.add_options()("calibration", po::value(&o.calibration_logs)->composing(),
                   "circles recording for the magnetometer calibration (repeatable: several "
                   "files of one recording); without it and --calibration-file the magnetometer "
                   "is calibrated from the drive alone")(
      "calibration-file", po::value(&o.calibration_file),
      "instead of --calibration: calibration.cfg written by an earlier nav run (dead-reckons a "
      "later drive with it)")("drive", po::value(&o.drive_logs)->composing(),
                              "driving recording (repeatable: several files of one recording)")(
      "out", po::value(&o.out_dir)->default_value(o.out_dir),
      "output folder (replaced when it holds an earlier nav run)")(
      "figures", po::value(&o.figures)->default_value(true), "draw the figures [bool]")(
      "python", po::value(&o.python),
      "Python interpreter with matplotlib for the figures (default: python3 on PATH, else "
      "/usr/bin/python3, the first that has matplotlib)")(
      "plot-script", po::value(&o.plot_script),
      "the plotting script (default: tools/plot/nav_plot.py or <prefix>/share/nav/nav_plot.py)")(
      "quiet,q", po::bool_switch(&quiet), "print only errors and the final summary")(
      "verbose,v", po::bool_switch(&verbose), "print every solver iteration too");
  ClosedFormChoices choices;
  po::options_description all;
  all.add(io)
      .add(LoadOptionsDescription(o.load, mounting))
      .add(RoleSegmentsDescription(o.segments))
      .add(ClosedFormOptionsDescription(o.closed_form, choices, o.metrics))
      .add(OptimiseSettingsDescription(o.optimise))
      .add(RunOnlyOptimiseDescription(o));
  po::variables_map values;
  if (!ParseCommandLine("run",
                        "[--calibration CIRCLES_LOG... | --calibration-file calibration.cfg] "
                        "--drive DRIVE_LOG... [--out DIR]\n  (no inputs: the embedded default "
                        "data datasets/default/circles.bag + drive.bag into ./nav-run; --drive "
                        "alone: the magnetometer calibrated from the drive)",
                        args, all, po::positional_options_description(), values)) {
    return false;
  }
  FinishLoadOptions(mounting, o.load);
  FinishClosedFormOptions(choices, o.closed_form);
  pipeline::CheckOptimiseSettings(o.optimise);
  o.closed_form.min_imu_rate_hz = o.load.min_imu_rate_hz;
  o.verbosity = quiet ? 0 : verbose ? 2 : 1;
  o.optimise.solver.report_progress = verbose;
  RequireOneCalibrationSource(o.calibration_logs, o.calibration_file);
  if (o.calibration_logs.empty() && o.calibration_file.empty() && o.drive_logs.empty()) {
    const std::string data = FindDefaultData();
    if (data.empty()) {
      throw Error(
          "no inputs given and the embedded default data (datasets/default/circles.bag, "
          "drive.bag) was not found: give --calibration CIRCLES_LOG --drive DRIVE_LOG");
    }
    o.calibration_logs = {(fs::path(data) / "circles.bag").string()};
    o.drive_logs = {(fs::path(data) / "drive.bag").string()};
    if (o.verbosity >= 1) {
      std::cout << "no inputs given: running on the embedded default data in " << data << "\n";
    }
  }
  for (const auto& [name, value] : values) {
    if (name == "help" || name == "config") continue;
    o.parameters.push_back(
        {name, AnyToString(value.value()) + (value.defaulted() ? "" : " (set)")});
  }
  return true;
}

int RunRun(const std::vector<std::string>& args) {
  RunOptions options;
  if (!ParseRunCommand(args, &options)) return 0;
  RunPipeline(options, std::cout);
  return 0;
}

}  // namespace nav::cli
