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
#include "nav/pipeline/comparison.h"
#include "nav/pipeline/optimise_pipeline.h"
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

// The optimised estimates: pipeline::RunOptimisePipeline (the problems of nav optimise), with its
// positions also in the closed-form result's frame (metres east/north of the first GPS fix in
// UTM; the pipeline's own frame is ENU about that fix) so both overlay in one figure. Times are
// the closed form's (seconds from the drive's first IMU sample).
struct Optimised {
  pipeline::OptimiseResult result;
  bool mag_fitted = false;                // false: the calibration came from a file
  std::vector<double> yaw_unwrapped_rad;  // yaw smoother at its keyframes, unwrapped
  std::vector<double> joint_yaw_unwrapped_rad;
  std::vector<double> joint_east_m, joint_north_m;  // joint smoother, closed-form frame
  std::vector<double> gps_east_m, gps_north_m;      // result.gps, closed-form frame
  // Joint smoother's marginal position covariances in the closed-form frame (J C J^T, J the
  // Jacobian of ENU -> UTM offset), at result.joint.covariance_keyframes; empty when none.
  std::vector<Eigen::Matrix2d> joint_position_covariance_m2;
  std::vector<metrics::OutageDurationMetrics> outages;  // joint smoother, GPS withheld
  std::size_t outage_solves = 0;
  // The held-out evaluation (empty with --holdout false); its optimised track in the closed-form
  // frame as well, so both held-out tracks overlay in one figure.
  std::optional<pipeline::HoldoutResult> holdout;
  pipeline::HoldoutTrack holdout_optimised_cf_frame;
  std::vector<SolverRecord> solver_records;
};

// One row of the comparison: the same metric for the closed-form estimate, the optimised one and
// the VN-100's onboard estimate where it applies (NaN where not). Lower (in magnitude) is better
// for every row but the counts.
struct ComparisonRow {
  std::string group, metric, unit;
  std::string closed_form_name, optimised_name;
  double closed_form = kNaN, optimised = kNaN, onboard = kNaN;
  bool lower_is_better = true;  // false for counts: no best value
  std::string Best() const;     // "closed_form" | "optimised" | "onboard" | ""
};

// RMS of a factor family's whitened residuals (residual / sigma) at the solution: about 1 when
// the family's sigma matches the data, well above when the problem trusts it too much.
struct ResidualFamily {
  std::string name, unit;  // unit of the residual before whitening
  std::size_t count = 0;
  double rms_whitened = kNaN;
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
  // Optimised constant name -> its 95 % interval (low, high).
  std::vector<std::pair<std::string, std::pair<double, double>>> intervals;
  std::vector<ResidualFamily> residual_families;  // from the exports
  std::vector<std::string> figures_written;       // file names under figures/
  std::string figures_message;                    // why figures are missing ("" when made)
  std::vector<std::string> files;                 // every file written, relative to the folder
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
