// The held-out GPS-free evaluation (docs/metrics.md, "Held-out evaluation"): learn on the first
// part of the drive, withhold every GPS fix after the split, judge the closed form and the
// optimised chain against those fixes. `nav compare` and `nav run` add its rows (group "holdout")
// to the comparison table (comparison.h) and write its tracks (holdout.csv).
#pragma once

#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/core/drive.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/pipeline/comparison.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/simulator.h"

namespace nav::pipeline {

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
