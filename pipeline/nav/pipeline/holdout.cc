#include "nav/pipeline/holdout.h"

#include <algorithm>
#include <cmath>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/core/time.h"
#include "nav/metrics/sim_truth.h"
#include "nav/pipeline/compared_series.h"
#include "nav/signal/signal.h"

namespace nav::pipeline {

using closed_form::ClosedFormResult;

void CheckHoldoutSplit(double split) {
  if (!(split > 0.0 && split < 1.0)) {
    throw Error("--holdout-split " + Significant(split) +
                ": expected the fraction of the drive's duration learned on, strictly between 0 "
                "and 1 (0.5: the first half)");
  }
}

double HoldoutSplitTime(const std::vector<double>& imu_t_s, double split) {
  CheckHoldoutSplit(split);
  if (imu_t_s.empty()) return kNaN;
  return imu_t_s.front() + split * (imu_t_s.back() - imu_t_s.front());
}

Drive DriveWithGpsBefore(const Drive& drive, double split_s) {
  Drive out;
  out.imu = drive.imu;
  out.metadata = drive.metadata;
  if (drive.imu.empty()) return out;
  const TimeNs split_ns = drive.imu.samples.front().time_ns + SecondsToNanos(split_s);
  const bool raw = drive.gps.raw_sentences.size() == drive.gps.fixes.size();
  for (std::size_t i = 0; i < drive.gps.fixes.size(); ++i) {
    if (drive.gps.fixes[i].time_ns >= split_ns) continue;
    out.gps.fixes.push_back(drive.gps.fixes[i]);
    if (raw) out.gps.raw_sentences.push_back(drive.gps.raw_sentences[i]);
  }
  return out;
}

closed_form::ClosedFormResult HoldoutClosedForm(const closed_form::ClosedFormPipeline& pipeline,
                                                const Drive* circles, const Drive& drive,
                                                double split_s) {
  closed_form::ClosedFormResult learning;
  const Drive before = DriveWithGpsBefore(drive, split_s);
  pipeline.Run(circles, before, &learning);
  return learning;
}

namespace {

// The truth from split_s on.
metrics::Truth TruthAfter(const metrics::Truth& truth, double split_s) {
  return metrics::TruthSamplesWhere(
      truth, [&truth, split_s](std::size_t i) { return truth.t_s[i] >= split_s; });
}

// Fixes at or after split_s of a (t, east, north) reference.
GpsSeries FixesAfter(const std::vector<double>& t_s, const std::vector<double>& east_m,
                     const std::vector<double>& north_m, double split_s) {
  GpsSeries w;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (t_s[i] < split_s) continue;
    w.t_s.push_back(t_s[i]);
    w.east_m.push_back(east_m[i]);
    w.north_m.push_back(north_m[i]);
  }
  return w;
}

HoldoutTrack MakeTrack(const GpsSeries& ref, const std::vector<metrics::Position2d>& estimate) {
  HoldoutTrack track;
  track.t_s = ref.t_s;
  track.gps_east_m = ref.east_m;
  track.gps_north_m = ref.north_m;
  for (std::size_t i = 0; i < ref.t_s.size(); ++i) {
    const metrics::Position2d p = i < estimate.size() ? estimate[i] : metrics::Position2d{};
    track.east_m.push_back(p.east_m);
    track.north_m.push_back(p.north_m);
    track.error_m.push_back(std::hypot(p.east_m - ref.east_m[i], p.north_m - ref.north_m[i]));
  }
  return track;
}

// Path length of the track's fixes from the first to the last one at most `horizon_s` after
// `start_s` [m].
double PathLength(const HoldoutTrack& track, double start_s, double horizon_s) {
  double length = 0.0;
  for (std::size_t i = 1; i < track.t_s.size() && track.t_s[i] <= start_s + horizon_s; ++i) {
    const double d = std::hypot(track.gps_east_m[i] - track.gps_east_m[i - 1],
                                track.gps_north_m[i] - track.gps_north_m[i - 1]);
    if (std::isfinite(d)) length += d;
  }
  return length;
}

// Course and speed after the split (the heading metric's plausible GPS intervals for the speed).
struct CourseAfter {
  std::vector<double> t_s, course_rad, speed_mps;  // for the heading
  std::vector<double> speed_t_s, plausible_speed_mps;
};
CourseAfter CourseAfterSplit(const closed_form::GpsVelocityResult& v, double split_s,
                             const metrics::HeadingOptions& heading) {
  CourseAfter c;
  const std::vector<bool> plausible =
      metrics::PlausibleGpsIntervals(v.t_s, v.speed_mps, heading.max_speed_change_mps2);
  for (std::size_t i = 0; i < v.t_s.size(); ++i) {
    if (v.t_s[i] < split_s) continue;
    c.t_s.push_back(v.t_s[i]);
    c.course_rad.push_back(v.course_enu_rad[i]);
    c.speed_mps.push_back(v.speed_mps[i]);
    if (i < plausible.size() && plausible[i]) {
      c.speed_t_s.push_back(v.t_s[i]);
      c.plausible_speed_mps.push_back(v.speed_mps[i]);
    }
  }
  return c;
}

// The joint smoother with every fix from split_s on withheld, globals free (learned from the
// fixes before), warm-started from the all-GPS solve.
solvers::JointSmootherResult HeldOutJointSolve(const OptimiseResult& o, double split_s) {
  if (o.joint_options.solve.gps_mode == solvers::GpsMode::kNone) return o.joint;
  solvers::JointSmootherOptions options = o.joint_options;
  if (options.solve.gps_mode == solvers::GpsMode::kAll) options.solve.outages.clear();
  options.solve.gps_mode = solvers::GpsMode::kOutages;
  options.solve.outages.push_back({split_s, o.t_s.back() + 1.0});
  options.covariance.compute = false;
  options.solve.settings.report_progress = false;
  return SmoothDrive(o.JointInput(), options, o.joint);
}

}  // namespace

HoldoutFigures HoldoutFiguresOf(const std::vector<double>& yaw_t_s,
                                const std::vector<double>& yaw_rad,
                                const std::vector<double>& speed_t_s,
                                const std::vector<double>& speed_mps, const HoldoutTrack& track,
                                const closed_form::GpsVelocityResult& course, double split_s,
                                const metrics::ClosedFormMetricsOptions& options) {
  HoldoutFigures f;
  std::vector<double> finite;
  for (double e : track.error_m) {
    if (std::isfinite(e)) finite.push_back(e);
  }
  f.position_rms_m = finite.empty() ? kNaN : signal::Rms(finite);
  f.drift =
      metrics::DriftAgainstReference(track.t_s, track.east_m, track.north_m, track.t_s,
                                     track.gps_east_m, track.gps_north_m, split_s, options.drift);
  if (!f.drift.horizons_s.empty()) {
    const double length = PathLength(track, split_s, f.drift.horizons_s.back());
    if (length > 0.0) f.last_horizon_percent = 100.0 * f.drift.error_m.back() / length;
  }
  const CourseAfter after = CourseAfterSplit(course, split_s, options.heading);
  if (!yaw_t_s.empty()) {
    f.heading_rms_deg = metrics::HeadingAgainstCourse(yaw_t_s, yaw_rad, after.t_s, after.course_rad,
                                                      after.speed_mps, options.heading)
                            .rms_deg;
  }
  if (!speed_t_s.empty()) {
    f.speed_rmse_mps = metrics::SpeedAgainstReference(speed_t_s, speed_mps, after.speed_t_s,
                                                      after.plausible_speed_mps)
                           .rmse_mps;
  }
  return f;
}

HoldoutTrack ClosedFormHoldoutTrack(const ClosedFormResult& full, const ClosedFormResult& learning,
                                    double split_s) {
  const GpsSeries ref = FixesAfter(full.gps.t_s, full.gps.east_m, full.gps.north_m, split_s);
  if (!learning.dead_reckoning.aligned || learning.imu.t_s.empty()) return MakeTrack(ref, {});
  const metrics::Outage outage{split_s, std::max(split_s, learning.imu.t_s.back()) + 1.0};
  return MakeTrack(ref, metrics::DeadReckoningOutageEstimator(learning)(outage, ref.t_s));
}

HoldoutResult EvaluateHoldout(const ClosedFormResult& full, const ClosedFormResult& learning,
                              const OptimiseResult& o, double split_s,
                              const metrics::ClosedFormMetricsOptions& options,
                              const sim::Truth* truth) {
  HoldoutResult result;
  result.split_s = split_s;
  if (!std::isfinite(split_s) || o.t_s.empty()) return result;
  result.joint = HeldOutJointSolve(o, split_s);
  const solvers::JointSmootherResult& joint = result.joint;

  // Closed form: dead reckoning through one outage from the split to the end.
  result.closed_form = ClosedFormHoldoutTrack(full, learning, split_s);
  // Optimised: the held-out solve as the GPS would read it.
  const GpsSeries gps = OptimisedGps(o);
  const GpsSeries opt_ref = FixesAfter(gps.t_s, gps.east_m, gps.north_m, split_s);
  result.optimised = MakeTrack(opt_ref, GpsReadingsAt(joint, opt_ref.t_s));

  const auto& course = full.gps_velocity;
  const HoldoutFigures fc = HoldoutFiguresOf(learning.imu.t_s, learning.DeadReckoningYawSeries(),
                                             learning.imu.t_s, learning.forward_velocity.speed_mps,
                                             result.closed_form, course, split_s, options);
  const HoldoutFigures fo = HoldoutFiguresOf(
      o.t_s, signal::Unwrap(SampledAt(o.t_s, [&](double t) { return joint.YawAt(t); })),
      joint.keyframe_time_s, joint.speed_mps, result.optimised, course, split_s, options);
  // The GPS-free heading of each side over the same part, for scale: the complementary filter
  // and the yaw smoother (gyro + magnetometer, no GPS in either).
  const HoldoutTrack none;
  const HoldoutFigures yc = HoldoutFiguresOf(learning.imu.t_s, learning.complementary.yaw_enu_rad,
                                             {}, {}, none, course, split_s, options);
  const HoldoutFigures yo = HoldoutFiguresOf(
      o.t_s, signal::Unwrap(SampledAt(o.t_s, [&](double t) { return o.yaw.YawAt(t); })), {}, {},
      none, course, split_s, options);

  ComparisonTable& table = result.table;
  table.Add("holdout", "heading_rms", "deg", fc.heading_rms_deg, fo.heading_rms_deg);
  table.Add("holdout", "heading_fused_rms", "deg", yc.heading_rms_deg, yo.heading_rms_deg);
  table.Add("holdout", "speed_rmse", "m/s", fc.speed_rmse_mps, fo.speed_rmse_mps);
  table.Add("holdout", "position_rms", "m", fc.position_rms_m, fo.position_rms_m);
  for (std::size_t h = 0; h < fc.drift.horizons_s.size(); ++h) {
    table.Add("holdout", "error_at_" + Significant(fc.drift.horizons_s[h]) + "s", "m",
              fc.drift.error_m[h], fo.drift.error_m[h]);
  }
  table.Add("holdout", "final_error", "m", fc.drift.final_error_m, fo.drift.final_error_m);
  table.Add("holdout", "final_error_percent", "%", fc.drift.final_error_percent,
            fo.drift.final_error_percent);
  if (!fc.drift.horizons_s.empty()) {
    table.Add("holdout", "error_at_" + Significant(fc.drift.horizons_s.back()) + "s_percent", "%",
              fc.last_horizon_percent, fo.last_horizon_percent);
  }
  table.Add("holdout", "split", "s", split_s, split_s);
  if (truth == nullptr) return result;
  // Against the truth after the split: heading (constant removed), speed and position.
  const TruthFrames both = TruthInBothFrames(full, o, *truth);
  const metrics::Truth closed_truth = TruthAfter(both.closed, split_s);
  const metrics::Truth opt_truth = TruthAfter(both.optimised, split_s);
  const auto tc =
      metrics::AgainstTruth(closed_truth, learning.imu.t_s, learning.DeadReckoningYawSeries(),
                            learning.forward_velocity.speed_mps, {}, {});
  const auto to = metrics::AgainstTruth(
      opt_truth, o.t_s, signal::Unwrap(SampledAt(o.t_s, [&](double t) { return joint.YawAt(t); })),
      SampledAt(o.t_s,
                [&](double t) {
                  return signal::InterpolateOne(joint.keyframe_time_s, joint.speed_mps, t);
                }),
      {}, {});
  table.Add("truth", "holdout_heading_rms", "deg", tc.heading_rms_deg, to.heading_rms_deg);
  table.Add("truth", "holdout_speed_rmse", "m/s", tc.speed_rmse_mps, to.speed_rmse_mps);
  if (!both.frames) return result;
  const auto pc = metrics::AgainstTruth(closed_truth, result.closed_form.t_s, {}, {},
                                        result.closed_form.east_m, result.closed_form.north_m);
  const auto po = metrics::AgainstTruth(
      opt_truth, o.t_s, {}, {}, SampledAt(o.t_s, [&](double t) { return joint.PositionAt(t).x(); }),
      SampledAt(o.t_s, [&](double t) { return joint.PositionAt(t).y(); }));
  table.Add("truth", "holdout_position_rms", "m", pc.position_rms_m, po.position_rms_m);
  return result;
}

}  // namespace nav::pipeline
