// Closed-form (nav/closed_form, the report's pipeline) against optimised (the Ceres problems of
// optimise_pipeline.h) on the same circles and drive, on the metrics of nav/metrics
// (docs/metrics.md), side by side; and both against the simulator's truth when given.
// `nav compare` prints this table (docs/solvers/compare.md, "nav compare") and writes it
// (comparison.csv, by the tools' export layer; ToText and ToMarkdown only format it).
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/simulator.h"

namespace nav::pipeline {

// One figure for both estimators (NaN where one has none).
struct ComparisonRow {
  std::string group;
  std::string metric;
  std::string unit;
  double closed_form = kNaN;
  double optimised = kNaN;
};

struct ComparisonTable {
  std::vector<ComparisonRow> rows;
  void Add(const std::string& group, const std::string& metric, const std::string& unit,
           double closed_form, double optimised) {
    rows.push_back({group, metric, unit, closed_form, optimised});
  }
  const ComparisonRow* Find(const std::string& group, const std::string& metric) const;
  std::string ToText() const;      // aligned columns for people
  std::string ToMarkdown() const;  // a GitHub table
};

struct CompareOptions {
  metrics::ClosedFormMetricsOptions metrics;  // heading, drift and outage options of both
  bool outages = true;  // the GPS-outage metric (grouped joint solves, JointOutageEstimator)
  // The held-out metric (EvaluateHoldout): learned on this fraction of the drive's duration,
  // judged against the GPS after it; the caller runs the closed form on the learning part.
  bool holdout = true;
  double holdout_split = 0.5;
};

// The rows (docs/solvers/compare.md lists them):
//   heading/{mag,fused,full}_{rms,p95}: against the GPS course (constant offset removed):
//     calibrated magnetometer (closed-form calibration | Ceres calibration), gyro + magnetometer
//     (complementary filter | yaw smoother), the yaw dead reckoning uses (closed-form | joint),
//   speed/{rmse,mean_error} (forward velocity | speed + bias problem), speed/rmse_joint,
//   dead_reckoning/*: GPS-free from the end of the closed-form alignment stretch (aligned dead
//     reckoning | joint smoother with GPS withheld from there on),
//   gps_outage/*: (closed-form dead reckoning | joint smoother with the outage withheld),
//   magnetometer/*: circles CV of |m_h| and heading RMS against the integrated gyro,
//   constant/*: hard iron, x_c (closed-form mean | Ceres), x_c 95 % interval.
// With a truth (the drive's, sim::ReadTruthCsv): truth/* errors of hard iron (also as % of the
// field), soft-iron axis ratio, x_c, heading (per source; for the magnetometer also the
// calibration's share and outside the disturbance bursts), speed, accelerometer bias and position
// (docs/metrics.md, "Against ground truth").
ComparisonTable CompareClosedFormAndOptimised(const closed_form::ClosedFormResult& closed,
                                              const OptimiseResult& optimised,
                                              const CompareOptions& options,
                                              const sim::Truth* truth = nullptr);

// The joint smoother of an optimise run with GPS withheld inside each outage: the GPS-outage
// metric's estimator. Outages of one duration placed by metrics::OutageErrors (every spacing_s
// from margin_s after `first_fix_s`) are solved in groups: the windows of a group are at least
// duration + 60 s apart and one Ceres solve withholds the GPS in all of them, so each answer
// uses no GPS inside its own window and has a minute of GPS on either side before the next
// withheld one. The outage asked for is always withheld. Each solve is a reduced problem
// (solvers::JointSmootherOptions::free_windows): only the windows and free_margin_s either side
// free, the rest of the trajectory and the globals held at the all-GPS solve it is warm-started
// from (infinite margin: the whole problem free). Results are cached per group; `log` (optional)
// counts the solves and receives a line per solve. `optimised` and `log` must outlive the
// estimator.
struct OutageSolveLog {
  std::size_t solves = 0;
  std::function<void(const std::string&)> line;  // may be empty
};
// A margin for the reduced re-solves (see JointOutageEstimator). Not the default: the trajectory
// held outside the margin comes from the all-GPS solve, which saw the withheld fixes, and their
// information leaks into the window (outage errors lower than the full re-solve's; the measured
// gap is in docs/benchmarks.md). The default re-solves the whole problem.
constexpr double kOutageFreeMarginS = 20.0;
constexpr double kOutageWholeProblem = std::numeric_limits<double>::infinity();
metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log = nullptr,
                                              double free_margin_s = kOutageWholeProblem);

// ---- Held-out GPS-free evaluation (docs/metrics.md, "Held-out evaluation") ------------------
// Learn on the first part of the drive, withhold every GPS fix after the split, judge both
// estimators against those fixes. The split is a fraction of the drive's duration (its IMU time
// span), strictly between 0 and 1; CheckHoldoutSplit throws nav::Error otherwise.
void CheckHoldoutSplit(double split);
// t_s.front() + split (t_s.back() - t_s.front()), seconds on the IMU times' origin.
double HoldoutSplitTime(const std::vector<double>& imu_t_s, double split);
// The drive with every GPS fix stamped at or after split_s (seconds from its first IMU sample)
// removed, IMU untouched.
Drive DriveWithGpsBefore(const Drive& drive, double split_s);
// The closed form as the held-out metric runs it: `pipeline` on DriveWithGpsBefore(drive,
// split_s), so its alignment, stops and speed see no GPS after the split (circles: as for the
// all-GPS run; the drive itself when it calibrates from the drive).
closed_form::ClosedFormResult HoldoutClosedForm(const closed_form::ClosedFormPipeline& pipeline,
                                                const Drive* circles, const Drive& drive,
                                                double split_s);

// One estimator at the withheld fixes (after the split), in its own GPS frame: the estimate, the
// fix and the distance between them [m].
struct HoldoutTrack {
  std::vector<double> t_s, east_m, north_m, gps_east_m, gps_north_m, error_m;
};
struct HoldoutResult {
  double split_s = kNaN;
  ComparisonTable table;  // group "holdout"
  // Closed form: its dead reckoning from the last fix before the split (the closed-form frame);
  // optimised: the held-out joint solve as the GPS would read it (the optimised ENU frame).
  HoldoutTrack closed_form, optimised;
  solvers::JointSmootherResult joint;  // the held-out solve
};
// One estimator's held-out figures (a column of EvaluateHoldout's rows): its yaw and speed
// series (either may be empty: NaN) against the course and plausible speeds of `course` (the GPS
// velocity of the whole drive) after the split, its track at the withheld fixes.
struct HoldoutFigures {
  double heading_rms_deg = kNaN, speed_rmse_mps = kNaN, position_rms_m = kNaN;
  metrics::DriftMetrics drift;         // from the split
  double last_horizon_percent = kNaN;  // error at the last horizon / GPS path length to it [%]
};
HoldoutFigures HoldoutFiguresOf(const std::vector<double>& yaw_t_s,
                                const std::vector<double>& yaw_rad,
                                const std::vector<double>& speed_t_s,
                                const std::vector<double>& speed_mps, const HoldoutTrack& track,
                                const closed_form::GpsVelocityResult& course, double split_s,
                                const metrics::ClosedFormMetricsOptions& options);
// The closed form's held-out track: `learning` (HoldoutClosedForm) dead-reckoned through one
// outage from the split to its end (metrics::DeadReckoningOutageEstimator), at the fixes of
// `full` after the split.
HoldoutTrack ClosedFormHoldoutTrack(const closed_form::ClosedFormResult& full,
                                    const closed_form::ClosedFormResult& learning, double split_s);

// The rows holdout/{heading_rms, heading_fused_rms, speed_rmse, position_rms, error_at_<h>s,
// final_error, final_error_percent, error_at_<last h>s_percent, split} over the GPS after
// split_s (heading_fused_rms: the complementary filter | the yaw smoother, GPS-free both):
//   closed form: `learning` (HoldoutClosedForm): its dead-reckoning yaw and forward speed, and
//     its dead reckoning rotated by the alignment of the learning part and anchored at the last
//     fix before the split (metrics::DeadReckoningOutageEstimator);
//   optimised: the joint smoother re-solved with every fix after the split withheld, warm-started
//     from the all-GPS solve, its globals free (learned from the fixes before the split); with
//     gps_mode none the all-GPS solve already is GPS-free and is used as it is.
// The references (GPS fixes, course and speed) come from `full`, the closed form on all the GPS,
// and from optimised.gps.
// With a truth (the drive's, sim::ReadTruthCsv) also truth/holdout_{heading_rms, speed_rmse,
// position_rms} after the split, each side in its own frame as the truth/* rows.
HoldoutResult EvaluateHoldout(const closed_form::ClosedFormResult& full,
                              const closed_form::ClosedFormResult& learning,
                              const OptimiseResult& optimised, double split_s,
                              const metrics::ClosedFormMetricsOptions& options,
                              const sim::Truth* truth = nullptr);

}  // namespace nav::pipeline
