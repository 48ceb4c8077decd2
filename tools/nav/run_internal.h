// Internals of `nav run` shared by run_pipeline.cc (stages), run_exports.cc (files) and
// run_report.cc (report.html). Not a public interface.
#pragma once

#include <chrono>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/core/drive.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/lever_arm.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/yaw_smoother.h"
#include "run_pipeline.h"

namespace nav::cli::run {

// One line per stage with its duration; solver summaries; --verbose adds every iteration.
class Progress {
 public:
  Progress(std::ostream& log, int verbosity, int stages)
      : log_(log), verbosity_(verbosity), stages_(stages) {}
  void Begin(const std::string& stage);
  void End(const std::string& detail = "");
  // "  <name>: N iterations, cost a -> b, last step s, <termination>" (+ iterations if verbose).
  void Solver(const std::string& name, const ceres::Solver::Summary& summary);
  void Note(const std::string& text);     // shown unless quiet
  void Verbose(const std::string& text);  // shown with --verbose only
  struct Timing {
    std::string stage;
    double seconds = 0.0;
  };
  const std::vector<Timing>& timings() const { return timings_; }

 private:
  std::ostream& log_;
  int verbosity_;
  int stages_;
  int index_ = 0;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
  std::vector<Timing> timings_;
};

// Summary text of a Ceres solve for the report (BriefReport plus the iteration table).
struct SolverRecord {
  std::string name;
  std::string brief;
  std::vector<std::string> iterations;  // "iter cost |step| |gradient|"
};
SolverRecord RecordSolver(const std::string& name, const ceres::Solver::Summary& summary);

// The optimised estimates on the closed-form result's series (same times, same GPS frame: metres
// east/north of the first fix in UTM).
struct Optimised {
  std::optional<solvers::MagCalibrationResult<2>> mag_fit;  // absent: calibration from a file
  solvers::MagCalibration2d mag_calibration;
  std::vector<double> circles_mag_yaw_rad;  // optimised calibration on the circles (unwrapped)
  std::vector<double> mag_yaw_rad;          // per drive IMU sample, unwrapped, NaN without mag
  solvers::YawSmootherResult yaw;
  std::vector<double> yaw_unwrapped_rad;  // yaw smoother, unwrapped
  solvers::AccelBiasResult speed;
  std::vector<solvers::LeverArmSample> lever_samples;
  std::optional<solvers::LeverArmResult> lever;
  std::string lever_message;  // why not estimated
  double lever_mean_of_ratio_m = kNaN;
  solvers::JointSmootherResult joint;
  std::vector<double> joint_yaw_unwrapped_rad;
  std::vector<double> joint_east_m, joint_north_m;
  std::vector<solvers::PlanarGpsFix> gps;
  std::vector<solvers::SpeedFix> gps_speed;
  std::vector<metrics::OutageDurationMetrics> outages;  // joint smoother, GPS withheld
  std::size_t outage_solves = 0;
  std::vector<SolverRecord> solver_records;
};

// One row of the comparison: the same metric for the closed-form estimate, the optimised one and
// the VN-100's onboard estimate where it applies (NaN where not). Lower is better for every row.
struct ComparisonRow {
  std::string group, metric, unit;
  std::string closed_form_name, optimised_name;
  double closed_form = kNaN, optimised = kNaN, onboard = kNaN;
  std::string Best() const;  // "closed_form" | "optimised" | "onboard" | ""
};

// Everything the exports and the report need.
struct RunData {
  const RunOptions* options = nullptr;
  Drive circles;
  bool has_circles = false;
  Drive drive;
  closed_form::ClosedFormResult closed_form;
  metrics::MetricsTable closed_form_metrics;
  Optimised optimised;
  std::vector<ComparisonRow> comparison;
  std::vector<metrics::MetricsRow> constants;  // with 95 % intervals where known (see below)
  std::vector<std::pair<std::string, std::string>> intervals;  // constant name -> "[lo, hi]"
  std::vector<std::string> figures_written;                    // file names under figures/
  std::string figures_message;     // why figures are missing ("" when made)
  std::vector<std::string> files;  // every file written, relative to the folder
};

// Number formatting shared by comparison.csv and report.html (%.6g, "nan").
std::string Number(double value);

// Exports (run_exports.cc): optimised CSVs, comparison.csv, TUM, GeoJSON, calibration.cfg.
void WriteExports(RunData& data, const std::string& dir);
// report.html (run_report.cc).
void WriteReport(const RunData& data, const std::string& dir,
                 const std::vector<Progress::Timing>& timings);
// The plotting script (tools/plot/nav_plot.py): found from the executable's location or the
// installed share folder; "" when not found.
std::string FindPlotScript(const RunOptions& options);

}  // namespace nav::cli::run
