#include "nav/pipeline/comparison.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

#include <Eigen/SVD>

#include "nav/core/error.h"
#include "nav/core/time.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/metrics/sim_truth.h"
#include "nav/signal/signal.h"

namespace nav::pipeline {

namespace {

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

std::string Pad(const std::string& text, std::size_t width) {
  return text + std::string(width > text.size() ? width - text.size() : 0, ' ');
}

}  // namespace

const ComparisonRow* ComparisonTable::Find(const std::string& group,
                                           const std::string& metric) const {
  for (const ComparisonRow& row : rows) {
    if (row.group == group && row.metric == metric) return &row;
  }
  return nullptr;
}

std::string ComparisonTable::ToText() const {
  std::size_t w_group = 5, w_metric = 6, w_unit = 4, w_closed = 11;
  for (const ComparisonRow& r : rows) {
    w_group = std::max(w_group, r.group.size());
    w_metric = std::max(w_metric, r.metric.size());
    w_unit = std::max(w_unit, r.unit.size());
    w_closed = std::max(w_closed, Number(r.closed_form).size());
  }
  std::ostringstream s;
  s << Pad("group", w_group) << "  " << Pad("metric", w_metric) << "  " << Pad("unit", w_unit)
    << "  " << Pad("closed_form", w_closed) << "  optimised\n";
  for (const ComparisonRow& r : rows) {
    s << Pad(r.group, w_group) << "  " << Pad(r.metric, w_metric) << "  " << Pad(r.unit, w_unit)
      << "  " << Pad(Number(r.closed_form), w_closed) << "  " << Number(r.optimised) << '\n';
  }
  return s.str();
}

std::string ComparisonTable::ToMarkdown() const {
  std::ostringstream s;
  s << "| group | metric | unit | closed-form | optimised |\n|---|---|---|---:|---:|\n";
  for (const ComparisonRow& r : rows) {
    s << "| " << r.group << " | " << r.metric << " | " << r.unit << " | " << Number(r.closed_form)
      << " | " << Number(r.optimised) << " |\n";
  }
  return s.str();
}

namespace {

// Outage k of a duration starts at first + k spacing; with G = ceil((duration + 60 s) / spacing)
// groups, group g holds k = g, g + G, g + 2G, ...
class GroupedOutageSolves {
 public:
  GroupedOutageSolves(const OptimiseResult& optimised, const metrics::OutageOptions& options,
                      double first_fix_s, OutageSolveLog* log, double free_margin_s)
      : optimised_(optimised),
        input_(optimised.JointInput()),
        spacing_s_(options.spacing_s),
        first_s_(first_fix_s + options.margin_s),
        last_s_(optimised.gps.empty() ? first_s_ : optimised.gps.back().time_s),
        free_margin_s_(free_margin_s),
        log_(log) {}

  std::vector<metrics::Position2d> operator()(const metrics::Outage& outage,
                                              const std::vector<double>& t_s) {
    const solvers::JointSmootherResult& joint = Solve(outage);
    std::vector<metrics::Position2d> out;
    for (double time : t_s) {
      const Eigen::Vector2d p = joint.GpsReadingAt(time);
      out.push_back({p.x(), p.y()});
    }
    return out;
  }

 private:
  const solvers::JointSmootherResult& Solve(const metrics::Outage& outage) {
    const double duration = outage.end_s - outage.start_s;
    const int groups = std::max(1, static_cast<int>(std::ceil((duration + 60.0) / spacing_s_)));
    const long k = std::lround((outage.start_s - first_s_) / spacing_s_);
    const int group = static_cast<int>(((k % groups) + groups) % groups);
    const std::pair<long, int> key{std::lround(duration * 1000.0), group};
    const auto cached = cache_.find(key);
    if (cached != cache_.end()) return cached->second;
    solvers::JointSmootherOptions options = optimised_.joint_options;
    options.gps_mode = solvers::GpsMode::kOutages;
    options.solver.report_progress = false;
    options.compute_covariance = false;
    options.outages.clear();
    for (long j = group; first_s_ + j * spacing_s_ + duration <= last_s_; j += groups) {
      options.outages.push_back({first_s_ + j * spacing_s_, first_s_ + j * spacing_s_ + duration});
    }
    options.outages.push_back({outage.start_s, outage.end_s});
    // The reduced problem: each window and free_margin_s either side free, the rest of the
    // trajectory and the globals held at the all-GPS solve (the GPS error states stay free).
    if (std::isfinite(free_margin_s_)) {
      for (const solvers::TimeWindow& w : options.outages) {
        options.free_windows.push_back({w.start_s - free_margin_s_, w.end_s + free_margin_s_});
      }
    }
    // Warm-started from the all-GPS solve: only the gaps move.
    const solvers::JointSmootherResult& joint =
        cache_.emplace(key, SmoothDrive(input_, options, optimised_.joint)).first->second;
    if (log_ != nullptr) {
      ++log_->solves;
      if (log_->line) {
        log_->line("outage group " + Number(duration) + " s #" + std::to_string(group) + ": " +
                   std::to_string(options.outages.size()) + " windows, " +
                   std::to_string(joint.summary.iterations.size()) + " iterations, cost " +
                   Number(joint.summary.final_cost));
      }
    }
    return joint;
  }

  const OptimiseResult& optimised_;
  const solvers::JointSmootherInput input_;
  double spacing_s_, first_s_, last_s_, free_margin_s_;
  OutageSolveLog* log_;
  std::map<std::pair<long, int>, solvers::JointSmootherResult> cache_;
};

}  // namespace

metrics::OutageEstimator JointOutageEstimator(const OptimiseResult& optimised,
                                              const metrics::OutageOptions& options,
                                              double first_fix_s, OutageSolveLog* log,
                                              double free_margin_s) {
  auto solves =
      std::make_shared<GroupedOutageSolves>(optimised, options, first_fix_s, log, free_margin_s);
  return [solves](const metrics::Outage& outage, const std::vector<double>& t_s) {
    return (*solves)(outage, t_s);
  };
}

namespace {

using closed_form::ClosedFormResult;

std::vector<double> Map(const std::vector<double>& t, const std::function<double(double)>& f) {
  std::vector<double> out;
  out.reserve(t.size());
  for (double time : t) out.push_back(f(time));
  return out;
}

struct Series2d {
  std::vector<double> east_m, north_m;
};
// The smoother's positions at times t: as the GPS would report them (against GPS fixes: the
// estimated GPS latency applied), or the true positions at t (against truth).
enum class PositionReference { kGps, kTruth };
Series2d JointPositions(const solvers::JointSmootherResult& joint, const std::vector<double>& t,
                        PositionReference reference) {
  Series2d out;
  for (double time : t) {
    const Eigen::Vector2d p =
        reference == PositionReference::kGps ? joint.GpsReadingAt(time) : joint.PositionAt(time);
    out.east_m.push_back(p.x());
    out.north_m.push_back(p.y());
  }
  return out;
}

struct GpsRef {
  std::vector<double> t_s, east_m, north_m;
};
GpsRef OptimisedGps(const OptimiseResult& o) {
  GpsRef ref;
  for (const auto& fix : o.gps) {
    ref.t_s.push_back(fix.time_s);
    ref.east_m.push_back(fix.enu_m.x());
    ref.north_m.push_back(fix.enu_m.y());
  }
  return ref;
}

void AddHeading(ComparisonTable& table, const ClosedFormResult& c, const std::string& name,
                const std::vector<double>& closed_yaw, const std::vector<double>& optimised_t,
                const std::vector<double>& optimised_yaw, const metrics::HeadingOptions& options) {
  const auto& course = c.gps_velocity;
  const metrics::HeadingMetrics hc = metrics::HeadingAgainstCourse(
      c.imu.t_s, closed_yaw, course.t_s, course.course_enu_rad, course.speed_mps, options);
  const metrics::HeadingMetrics ho = metrics::HeadingAgainstCourse(
      optimised_t, optimised_yaw, course.t_s, course.course_enu_rad, course.speed_mps, options);
  table.Add("heading", name + "_rms", "deg", hc.rms_deg, ho.rms_deg);
  table.Add("heading", name + "_p95", "deg", hc.p95_deg, ho.p95_deg);
  table.Add("heading", name + "_count", "-", static_cast<double>(hc.count),
            static_cast<double>(ho.count));
}

void AddSpeed(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
              const metrics::HeadingOptions& heading) {
  // Against the plausible GPS intervals only (the heading metric's outlier rule).
  const std::vector<bool> plausible = metrics::PlausibleGpsIntervals(
      c.gps_velocity.t_s, c.gps_velocity.speed_mps, heading.max_speed_change_mps2);
  std::vector<double> ref_t, ref_v;
  for (std::size_t i = 0; i < plausible.size(); ++i) {
    if (!plausible[i]) continue;
    ref_t.push_back(c.gps_velocity.t_s[i]);
    ref_v.push_back(c.gps_velocity.speed_mps[i]);
  }
  const auto closed =
      metrics::SpeedAgainstReference(c.imu.t_s, c.forward_velocity.speed_mps, ref_t, ref_v);
  const auto speed = metrics::SpeedAgainstReference(o.t_s, o.speed_series_mps, ref_t, ref_v);
  const auto joint = metrics::SpeedAgainstReference(
      o.t_s,
      Map(o.t_s,
          [&](double t) {
            return signal::InterpolateOne(o.joint.keyframe_time_s, o.joint.speed_mps, t);
          }),
      ref_t, ref_v);
  table.Add("speed", "rmse", "m/s", closed.rmse_mps, speed.rmse_mps);
  table.Add("speed", "mean_error", "m/s", closed.mean_error_mps, speed.mean_error_mps);
  table.Add("speed", "rmse_joint", "m/s", closed.rmse_mps, joint.rmse_mps);
}

// GPS-free from the end of the closed-form alignment stretch: the closed-form aligned dead
// reckoning, and the joint smoother with every fix from there on withheld and its globals held
// at the values the all-GPS solve learned (GPS-free dead reckoning with the constants it
// learned; re-estimating them from the few fixes before the start is what the closed form's
// alignment does not have to do either: on ramirez-adr's 50 s stretch, mostly parked, the GPS
// time offset went to 4.5 s and the heading offset 45 deg away from the all-GPS value).
void AddDrift(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
              const metrics::DriftOptions& options) {
  const auto& dr = c.dead_reckoning;
  if (!dr.aligned || c.gps.size() < 2 || o.gps.size() < 2) return;
  const double start = std::isfinite(dr.alignment_end_s) ? dr.alignment_end_s : c.gps.t_s.front();
  const metrics::DriftMetrics closed =
      metrics::DriftAgainstReference(c.imu.t_s, dr.east_aligned_m, dr.north_aligned_m, c.gps.t_s,
                                     c.gps.east_m, c.gps.north_m, start, options);
  solvers::JointSmootherOptions joint_options = solvers::WithGlobalsHeld(o.joint_options, o.joint);
  joint_options.gps_mode = solvers::GpsMode::kOutages;
  joint_options.outages = {{start, o.t_s.back() + 1.0}};
  joint_options.compute_covariance = false;
  // Warm-started from the all-GPS solve. Each fix against the position at the time it measured:
  // the smoother's model of a fix stamped t is p(t - d), d its GPS time offset (learned, held
  // above), so the estimate is taken as the GPS would report it (solvers::PositionReportedAt).
  // Without this a d of 0.5 s costs 2 m at 4 m/s (patel-avish's circles).
  const solvers::JointSmootherResult joint = SmoothDrive(o.JointInput(), joint_options, o.joint);
  const Series2d p = JointPositions(joint, o.t_s, PositionReference::kGps);
  const GpsRef ref = OptimisedGps(o);
  const metrics::DriftMetrics optimised = metrics::DriftAgainstReference(
      o.t_s, p.east_m, p.north_m, ref.t_s, ref.east_m, ref.north_m, start, options);
  for (std::size_t h = 0; h < closed.horizons_s.size(); ++h) {
    table.Add("dead_reckoning", "error_at_" + Number(closed.horizons_s[h]) + "s", "m",
              closed.error_m[h], optimised.error_m[h]);
  }
  table.Add("dead_reckoning", "final_error", "m", closed.final_error_m, optimised.final_error_m);
  table.Add("dead_reckoning", "final_error_percent", "%", closed.final_error_percent,
            optimised.final_error_percent);
}

void AddOutages(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
                const metrics::OutageOptions& options) {
  if (c.gps.size() < 2 || o.gps.size() < 2) return;
  const auto closed = metrics::OutageErrors(c.gps.t_s, c.gps.east_m, c.gps.north_m,
                                            metrics::DeadReckoningOutageEstimator(c), options);
  const GpsRef ref = OptimisedGps(o);
  const auto optimised = metrics::OutageErrors(
      ref.t_s, ref.east_m, ref.north_m, JointOutageEstimator(o, options, ref.t_s.front()), options);
  for (std::size_t i = 0; i < closed.size() && i < optimised.size(); ++i) {
    const std::string name = "outage_" + Number(closed[i].duration_s) + "s";
    table.Add("gps_outage", name + "_count", "-", static_cast<double>(closed[i].outages),
              static_cast<double>(optimised[i].outages));
    table.Add("gps_outage", name + "_mean", "m", closed[i].mean_error_m, optimised[i].mean_error_m);
    table.Add("gps_outage", name + "_max", "m", closed[i].max_error_m, optimised[i].max_error_m);
  }
}

// solvers::On the closed-form's circles arrays: CV of the calibrated horizontal magnitude and the
// heading RMS against the integrated gyro (offset and linear drift removed), per calibration.
void AddMagQuality(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o) {
  if (!c.calibrated) return;
  const closed_form::ImuArrays& circles = c.circles;
  const std::vector<double> gyro = signal::CumulativeTrapezoid(circles.t_s, circles.gyro_z_radps);
  const closed_form::MagYawResult yaw = closed_form::MagnetometerYaw(
      circles.mag_x_tesla, circles.mag_y_tesla, c.calibration.calibration);
  std::vector<double> x, y, yaw_opt;
  for (std::size_t k = 0; k < circles.size(); ++k) {
    const Eigen::Vector2d m(circles.mag_x_tesla[k], circles.mag_y_tesla[k]);
    const Eigen::Vector2d corrected = o.mag.calibration.Correct(m);
    x.push_back(corrected.x());
    y.push_back(corrected.y());
    yaw_opt.push_back(m.allFinite() ? solvers::CalibratedYawEnu(o.mag.calibration, m) : kNaN);
  }
  const metrics::MagQuality closed =
      metrics::MagnetometerQuality(yaw.calibrated_x_tesla, yaw.calibrated_y_tesla, circles.t_s,
                                   yaw.calibrated_yaw_enu_rad, gyro);
  const metrics::MagQuality optimised =
      metrics::MagnetometerQuality(x, y, circles.t_s, signal::Unwrap(yaw_opt), gyro);
  table.Add("magnetometer", "circles_cv", "-", closed.cv, optimised.cv);
  // Without circles (the drive stands in for them) the gyro integral drifts over the drive's
  // length far beyond the linear drift the heading row removes: that row would measure the gyro.
  if (o.mag_from_drive) return;
  table.Add("magnetometer", "circles_heading_rms_vs_gyro", "deg", closed.heading_rms_deg,
            optimised.heading_rms_deg);
}

// A global of the joint smoother by name (nullptr when absent or not estimated).
const solvers::JointGlobalEstimate* JointGlobal(const OptimiseResult& o, const std::string& name) {
  for (const auto& g : o.joint.globals) {
    if (g.name == name && g.estimated) return &g;
  }
  return nullptr;
}

void AddConstants(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o) {
  const auto& cal = c.calibration.calibration;
  table.Add("constant", "hard_iron_x", "T", cal.center_x_tesla,
            o.mag.calibration.hard_iron_tesla.x());
  table.Add("constant", "hard_iron_y", "T", cal.center_y_tesla,
            o.mag.calibration.hard_iron_tesla.y());
  const double x_c = o.lever ? o.lever->x_c_m : kNaN;
  table.Add("constant", "x_c", "m", c.lever_arm.x_c_m, x_c);
  table.Add("constant", "x_c_ci95_low", "m", kNaN, o.lever ? o.lever->x_c_ci95_low_m : kNaN);
  table.Add("constant", "x_c_ci95_high", "m", kNaN, o.lever ? o.lever->x_c_ci95_high_m : kNaN);
  // The joint smoother's globals, with their 95 % intervals.
  for (const auto& g : o.joint.globals) {
    if (!g.estimated) continue;
    table.Add("constant", g.name + "_joint", g.unit, kNaN, g.value);
    table.Add("constant", g.name + "_joint_ci95_low", g.unit, kNaN, g.ci95_low);
    table.Add("constant", g.name + "_joint_ci95_high", g.unit, kNaN, g.ci95_high);
  }
}

// Axis ratio of an ellipse mapped by a 2x2 matrix: largest / smallest singular value.
double AxisRatio(const Eigen::Matrix2d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(m);
  return svd.singularValues()(0) / svd.singularValues()(1);
}

// Accelerometer bias against the truth (docs/metrics.md, "Accelerometer bias against truth"):
// the joint smoother's b_a against the case x bias b_x; the speed + bias problem's b + p (its
// road-gravity state p, 0 when not modelled) against b_x + g sin(case pitch), since that problem
// cannot split a constant grade from the bias; the joint's b_a + g sin(theta) likewise.
void AddAccelBiasTruth(ComparisonTable& table, const OptimiseResult& o, const sim::Truth& truth) {
  const metrics::AccelBiasTruth b = metrics::AccelBiasTruthSeries(truth, o.t0_ns);
  std::vector<double> with_gravity(b.t_s.size());
  for (std::size_t i = 0; i < b.t_s.size(); ++i) {
    with_gravity[i] = b.bias_x_mps2[i] + b.gravity_x_mps2[i];
  }
  const solvers::AccelBiasResult& speed = o.speed;
  std::vector<double> standalone;
  for (std::size_t i = 0; i < speed.keyframe_time_s.size(); ++i) {
    const double p = speed.road_gravity_mps2.empty() ? 0.0 : speed.road_gravity_mps2[i];
    standalone.push_back(speed.BiasAt(speed.keyframe_time_s[i]) + p);
  }
  const solvers::JointSmootherResult& j = o.joint;
  std::vector<double> joint_with_gravity;
  for (std::size_t i = 0; i < j.keyframe_time_s.size(); ++i) {
    const double pitch = i < j.pitch_rad.size() ? j.pitch_rad[i] : kNaN;
    joint_with_gravity.push_back(j.accel_bias_mps2[i] +
                                 o.joint_options.gravity_mps2 * std::sin(pitch));
  }
  table.Add(
      "truth", "accel_bias_rms_error_joint", "m/s^2", kNaN,
      metrics::RmsErrorAtTruthTimes(j.keyframe_time_s, j.accel_bias_mps2, b.t_s, b.bias_x_mps2));
  table.Add(
      "truth", "accel_bias_gravity_rms_error_joint", "m/s^2", kNaN,
      metrics::RmsErrorAtTruthTimes(j.keyframe_time_s, joint_with_gravity, b.t_s, with_gravity));
  table.Add("truth", "accel_bias_rms_error", "m/s^2", kNaN,
            metrics::RmsErrorAtTruthTimes(speed.keyframe_time_s, standalone, b.t_s, with_gravity));
}

// Magnetometer heading against the truth beyond the all-in heading_mag_rms (docs/metrics.md,
// "Magnetometer heading against truth"): the error the calibration alone causes (estimated against
// true calibration on the same level-equivalent readings) and the all-in error outside the
// disturbance bursts.
void AddMagTruth(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
                 const sim::Truth& truth, const metrics::Truth& closed_truth,
                 const metrics::Truth& opt_truth) {
  const metrics::LevelMagSamples level =
      metrics::LevelMagnetometerSamples(truth, o.t0_ns, o.t_s, o.mag_xy_tesla);
  std::vector<double> x, y, yaw_opt;
  for (const Eigen::Vector2d& m : level.level_xy_tesla) {
    x.push_back(m.x());
    y.push_back(m.y());
    yaw_opt.push_back(solvers::CalibratedYawEnu(o.mag.calibration, m));
  }
  const std::vector<double> yaw_closed =
      closed_form::MagnetometerYaw(x, y, c.calibration.calibration).calibrated_yaw_enu_rad;
  metrics::Truth reference;
  reference.t_s = level.t_s;
  reference.yaw_enu_rad = level.true_calibration_yaw_enu_rad;
  const auto hc = metrics::AgainstTruth(reference, level.t_s, yaw_closed, {}, {}, {});
  const auto ho = metrics::AgainstTruth(reference, level.t_s, yaw_opt, {}, {}, {});
  table.Add("truth", "heading_mag_calibration_rms", "deg", hc.heading_rms_deg, ho.heading_rms_deg);
  const auto qc = metrics::AgainstTruth(metrics::OutsideMagDisturbances(closed_truth, truth),
                                        c.imu.t_s, c.mag_yaw.calibrated_yaw_enu_rad, {}, {}, {});
  const auto qo = metrics::AgainstTruth(metrics::OutsideMagDisturbances(opt_truth, truth), o.t_s,
                                        signal::Unwrap(o.mag_yaw_enu_rad), {}, {}, {});
  table.Add("truth", "heading_mag_undisturbed_rms", "deg", qc.heading_rms_deg, qo.heading_rms_deg);
}

// How well the joint smoother's position covariance P covers its error e against the truth, at
// the keyframes with a covariance: the share of e inside the 95 % ellipse (e^solvers::T P^-1 e
// <= 5.991, chi^2 with 2 degrees of freedom; 0.95 for an honest P), the RMS of the reported sigma
// per axis sqrt(trace P / 2) and the RMS error per axis at the same keyframes [m].
void AddPositionCovarianceTruth(ComparisonTable& table, const solvers::JointSmootherResult& joint,
                                const metrics::Truth& truth) {
  constexpr double kChiSquare2Dof95 = 5.991;
  double inside = 0.0, sigma_sq = 0.0, error_sq = 0.0, count = 0.0;
  for (std::size_t j = 0; j < joint.covariance_keyframes.size(); ++j) {
    const std::size_t i = joint.covariance_keyframes[j];
    const double t = joint.keyframe_time_s[i];
    const Eigen::Vector2d e = joint.position_enu_m[i] -
                              Eigen::Vector2d(signal::InterpolateOne(truth.t_s, truth.east_m, t),
                                              signal::InterpolateOne(truth.t_s, truth.north_m, t));
    const Eigen::Matrix2d& p = joint.position_covariance_m2[j];
    const double det =
        p(0, 0) * p(1, 1) - p(0, 1) * p(1, 0);  // e^solvers::T P^-1 e by the 2x2 inverse
    if (!e.allFinite() || !(det > 0.0)) continue;
    const double mahalanobis_sq =
        (p(1, 1) * e.x() * e.x() - 2.0 * p(0, 1) * e.x() * e.y() + p(0, 0) * e.y() * e.y()) / det;
    inside += mahalanobis_sq <= kChiSquare2Dof95 ? 1.0 : 0.0;
    sigma_sq += p.trace() / 2.0;
    error_sq += e.squaredNorm() / 2.0;
    count += 1.0;
  }
  if (count == 0.0) return;
  table.Add("truth", "position_ci95_coverage", "-", kNaN, inside / count);
  table.Add("truth", "position_sigma_rms", "m", kNaN, std::sqrt(sigma_sq / count));
  table.Add("truth", "position_error_rms_at_sigma", "m", kNaN, std::sqrt(error_sq / count));
}

// The joint smoother's GPS factors at the solution: RMS of the whitened residuals
// solvers::GpsFixResidual / (sigma_gps HDOP) over both axes of every fix (no robust loss: outliers
// count), and 1.4826 times their median absolute value (robust; about 1 when sigma_gps fits the
// white error the smoother leaves).
void AddGpsResiduals(ComparisonTable& table, const OptimiseResult& o) {
  std::vector<double> whitened, magnitude;
  for (const solvers::PlanarGpsFix& fix : o.gps) {
    const Eigen::Vector2d r = o.joint.GpsFixResidual(fix) / o.GpsFixSigma(fix);
    if (!r.allFinite()) continue;
    for (int a = 0; a < 2; ++a) {
      whitened.push_back(r(a));
      magnitude.push_back(std::fabs(r(a)));
    }
  }
  if (whitened.empty()) return;
  table.Add("gps_residual", "whitened_rms", "-", kNaN, signal::Rms(whitened));
  table.Add("gps_residual", "whitened_robust_sigma", "-", kNaN, 1.4826 * signal::Median(magnitude));
}

// The joint smoother's GPS error model as applied (OptimiseResult::gps_error_model): whether it
// has Gauss-Markov error states (1) or not (0), its white sigma at HDOP 1, bias sigma and
// correlation time, and with auto the white solve's residual lag-one correlation and diffusion.
void AddGpsErrorModel(ComparisonTable& table, const OptimiseResult& o) {
  const solvers::GpsErrorModelEstimate& e = o.gps_error_model;
  table.Add("gps_error", "gauss_markov", "bool", kNaN, e.chosen == "gauss-markov" ? 1.0 : 0.0);
  table.Add("gps_error", "white_sigma", "m", kNaN, e.white_sigma_m);
  table.Add("gps_error", "bias_sigma", "m", kNaN, e.bias_sigma_m);
  table.Add("gps_error", "bias_tau", "s", kNaN, e.bias_tau_s);
  if (!std::isfinite(e.residuals.lag1_correlation)) return;
  table.Add("gps_error", "residual_lag1_correlation", "-", kNaN, e.residuals.lag1_correlation);
  table.Add("gps_error", "diffusion", "m^2/s", kNaN, e.residuals.diffusion_m2_per_s);
}

// The truth in the closed-form's frame (UTM about its first fix) and in the optimised one's (ENU
// about its first fix); frames false (positions the simulator's own) when either lacks a GPS
// origin.
struct TruthFrames {
  metrics::Truth closed, optimised;
  bool frames = false;
};
TruthFrames TruthInBothFrames(const ClosedFormResult& c, const OptimiseResult& o,
                              const sim::Truth& truth) {
  const sim::TruthConstants& k = truth.constants;
  const LocalEnu sim_enu(k.origin_latitude_deg, k.origin_longitude_deg, k.origin_altitude_m);
  TruthFrames out;
  out.closed = metrics::TruthFromSimulation(truth, c.t0_ns, Eigen::Vector2d::Zero());
  out.optimised = out.closed;
  out.frames = c.gps.size() >= 1 && o.gps_origin_lla.allFinite();
  if (!out.frames) return out;
  const LocalEnu opt_enu(o.gps_origin_lla.x(), o.gps_origin_lla.y(), o.gps_origin_lla.z());
  for (std::size_t i = 0; i < truth.samples.size(); ++i) {
    const Eigen::Vector3d lla = sim_enu.Reverse(truth.samples[i].position_enu_m);
    const UtmCoordinate utm = LatLonToUtm(lla.x(), lla.y());
    out.closed.east_m[i] = utm.easting_m - c.gps.origin_easting_m;
    out.closed.north_m[i] = utm.northing_m - c.gps.origin_northing_m;
    const Eigen::Vector3d enu = opt_enu.Forward(lla.x(), lla.y(), lla.z());
    out.optimised.east_m[i] = enu.x();
    out.optimised.north_m[i] = enu.y();
  }
  return out;
}

// The truth from split_s on.
metrics::Truth TruthAfter(const metrics::Truth& truth, double split_s) {
  return metrics::TruthSamplesWhere(
      truth, [&truth, split_s](std::size_t i) { return truth.t_s[i] >= split_s; });
}

// The truth positions in the closed-form's frame (UTM about its first fix) and in the optimised
// one's (ENU about its first fix).
void AddTruth(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
              const sim::Truth& truth) {
  const sim::TruthConstants& k = truth.constants;
  const double field = k.earth_field_enu_tesla.norm();
  // What a 2D fit of the horizontal components can determine on level circles: with the case
  // reading m = S M^solvers::T R_z(psi)^solvers::T f + h (M the mount, case -> vehicle), the centre
  // of the ellipse is (h + S M^solvers::T (0, 0, f_up))_xy and its shape the map (S
  // M^solvers::T)_xy,xy of the horizontal field.
  const metrics::HorizontalMagTruth horizontal = metrics::TrueHorizontalCalibration(k);
  const Eigen::Vector2d& hard_true = horizontal.center_tesla;
  const Eigen::Vector2d hard_closed(c.calibration.calibration.center_x_tesla,
                                    c.calibration.calibration.center_y_tesla);
  const Eigen::Vector2d hard_opt = o.mag.calibration.hard_iron_tesla;
  table.Add("truth", "hard_iron_error", "T", (hard_closed - hard_true).norm(),
            (hard_opt - hard_true).norm());
  table.Add("truth", "hard_iron_error_of_field", "%",
            100.0 * (hard_closed - hard_true).norm() / field,
            100.0 * (hard_opt - hard_true).norm() / field);
  const double ratio_true = AxisRatio(horizontal.map);
  table.Add("truth", "soft_iron_axis_ratio_error", "-",
            c.calibration.calibration.sigma - ratio_true,
            AxisRatio(o.mag.calibration.soft_iron) - ratio_true);
  const double x_c_true = k.lever_arm_m.x();
  table.Add("truth", "x_c_error", "m", c.lever_arm.x_c_m - x_c_true,
            o.lever ? o.lever->x_c_m - x_c_true : kNaN);
  table.Add("truth", "x_c_ci95_contains_truth", "bool", kNaN,
            o.lever ? (o.lever->x_c_ci95_low_m <= x_c_true && x_c_true <= o.lever->x_c_ci95_high_m)
                    : kNaN);
  const solvers::JointGlobalEstimate* joint_x_c = JointGlobal(o, "lever_arm_x_c");
  table.Add("truth", "x_c_error_joint", "m", c.lever_arm.x_c_m - x_c_true,
            joint_x_c ? joint_x_c->value - x_c_true : kNaN);
  table.Add("truth", "x_c_ci95_contains_truth_joint", "bool", kNaN,
            joint_x_c && std::isfinite(joint_x_c->sigma)
                ? (joint_x_c->ci95_low <= x_c_true && x_c_true <= joint_x_c->ci95_high)
                : kNaN);
  const solvers::JointGlobalEstimate* latency = JointGlobal(o, "gps_latency");
  table.Add("truth", "gps_latency_error_joint", "s", kNaN,
            latency ? latency->value - k.gps_latency_s : kNaN);

  // Truth in both frames.
  const TruthFrames both = TruthInBothFrames(c, o, truth);
  const metrics::Truth& closed_truth = both.closed;
  const metrics::Truth& opt_truth = both.optimised;
  const bool frames = both.frames;
  auto heading = [&](const std::string& name, const std::vector<double>& closed_yaw,
                     const std::vector<double>& opt_yaw) {
    const auto hc = metrics::AgainstTruth(closed_truth, c.imu.t_s, closed_yaw, {}, {}, {});
    const auto ho = metrics::AgainstTruth(opt_truth, o.t_s, opt_yaw, {}, {}, {});
    table.Add("truth", "heading_" + name + "_rms", "deg", hc.heading_rms_deg, ho.heading_rms_deg);
  };
  if (c.has_mag) {
    heading("mag", c.mag_yaw.calibrated_yaw_enu_rad, signal::Unwrap(o.mag_yaw_enu_rad));
    AddMagTruth(table, c, o, truth, closed_truth, opt_truth);
  }
  heading("fused", c.complementary.yaw_enu_rad,
          signal::Unwrap(Map(o.t_s, [&](double t) { return o.yaw.YawAt(t); })));
  heading("full", c.DeadReckoningYawSeries(),
          signal::Unwrap(Map(o.t_s, [&](double t) { return o.joint.YawAt(t); })));
  const auto sc =
      metrics::AgainstTruth(closed_truth, c.imu.t_s, {}, c.forward_velocity.speed_mps, {}, {});
  const auto so = metrics::AgainstTruth(opt_truth, o.t_s, {}, o.speed_series_mps, {}, {});
  table.Add("truth", "speed_rmse", "m/s", sc.speed_rmse_mps, so.speed_rmse_mps);
  const auto sj =
      metrics::AgainstTruth(opt_truth, o.joint.keyframe_time_s, {}, o.joint.speed_mps, {}, {});
  table.Add("truth", "speed_rmse_joint", "m/s", sc.speed_rmse_mps, sj.speed_rmse_mps);
  AddAccelBiasTruth(table, o, truth);
  if (!frames) return;
  // Position: the closed-form's GPS-aligned dead reckoning against the joint smoother (all GPS).
  const Series2d joint = JointPositions(o.joint, o.t_s, PositionReference::kTruth);
  const auto pc =
      metrics::AgainstTruth(closed_truth, c.imu.t_s, {}, {}, c.dead_reckoning.east_aligned_m,
                            c.dead_reckoning.north_aligned_m);
  const auto po = metrics::AgainstTruth(opt_truth, o.t_s, {}, {}, joint.east_m, joint.north_m);
  table.Add("truth", "position_rms", "m", pc.position_rms_m, po.position_rms_m);
  AddPositionCovarianceTruth(table, o.joint, opt_truth);
  // The GPS fixes themselves, for scale (the same fixes in both frames).
  const GpsRef ref = OptimisedGps(o);
  std::vector<double> distance;
  for (std::size_t i = 0; i < ref.t_s.size(); ++i) {
    const double e = signal::InterpolateOne(opt_truth.t_s, opt_truth.east_m, ref.t_s[i]);
    const double n = signal::InterpolateOne(opt_truth.t_s, opt_truth.north_m, ref.t_s[i]);
    const double d = std::hypot(ref.east_m[i] - e, ref.north_m[i] - n);
    if (std::isfinite(d)) distance.push_back(d);
  }
  const double gps_rms = signal::Rms(distance);
  table.Add("truth", "gps_fix_position_rms", "m", gps_rms, gps_rms);
}

}  // namespace

ComparisonTable CompareClosedFormAndOptimised(const ClosedFormResult& closed,
                                              const OptimiseResult& optimised,
                                              const CompareOptions& options,
                                              const sim::Truth* truth) {
  ComparisonTable table;
  const auto& c = closed;
  const auto& o = optimised;
  const bool has_gps = c.gps.size() >= 2 && o.gps.size() >= 2;
  if (has_gps) {
    if (c.has_mag) {
      AddHeading(table, c, "mag", c.mag_yaw.calibrated_yaw_enu_rad, o.t_s,
                 signal::Unwrap(o.mag_yaw_enu_rad), options.metrics.heading);
    }
    AddHeading(table, c, "fused", c.complementary.yaw_enu_rad, o.t_s,
               signal::Unwrap(Map(o.t_s, [&](double t) { return o.yaw.YawAt(t); })),
               options.metrics.heading);
    AddHeading(table, c, "full", c.DeadReckoningYawSeries(), o.t_s,
               signal::Unwrap(Map(o.t_s, [&](double t) { return o.joint.YawAt(t); })),
               options.metrics.heading);
    AddSpeed(table, c, o, options.metrics.heading);
    AddDrift(table, c, o, options.metrics.drift);
    if (options.outages) AddOutages(table, c, o, options.metrics.outage);
  }
  if (has_gps) AddGpsResiduals(table, o);
  if (has_gps) AddGpsErrorModel(table, o);
  AddMagQuality(table, c, o);
  AddConstants(table, c, o);
  if (truth != nullptr) AddTruth(table, c, o, *truth);
  return table;
}

// ---- Held-out evaluation ------------------------------------------------------------------------

void CheckHoldoutSplit(double split) {
  if (!(split > 0.0 && split < 1.0)) {
    throw Error("--holdout-split " + Number(split) +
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

// Fixes at or after split_s of a (t, east, north) reference.
struct Withheld {
  std::vector<double> t_s, east_m, north_m;
};
Withheld FixesAfter(const std::vector<double>& t_s, const std::vector<double>& east_m,
                    const std::vector<double>& north_m, double split_s) {
  Withheld w;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (t_s[i] < split_s) continue;
    w.t_s.push_back(t_s[i]);
    w.east_m.push_back(east_m[i]);
    w.north_m.push_back(north_m[i]);
  }
  return w;
}

HoldoutTrack MakeTrack(const Withheld& ref, const std::vector<metrics::Position2d>& estimate) {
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
  if (o.joint_options.gps_mode == solvers::GpsMode::kNone) return o.joint;
  solvers::JointSmootherOptions options = o.joint_options;
  if (options.gps_mode == solvers::GpsMode::kAll) options.outages.clear();
  options.gps_mode = solvers::GpsMode::kOutages;
  options.outages.push_back({split_s, o.t_s.back() + 1.0});
  options.compute_covariance = false;
  options.solver.report_progress = false;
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
  const Withheld ref = FixesAfter(full.gps.t_s, full.gps.east_m, full.gps.north_m, split_s);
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
  const GpsRef gps = OptimisedGps(o);
  const Withheld opt_ref = FixesAfter(gps.t_s, gps.east_m, gps.north_m, split_s);
  std::vector<metrics::Position2d> opt_positions;
  for (double t : opt_ref.t_s) {
    const Eigen::Vector2d p = joint.GpsReadingAt(t);
    opt_positions.push_back({p.x(), p.y()});
  }
  result.optimised = MakeTrack(opt_ref, opt_positions);

  const auto& course = full.gps_velocity;
  const HoldoutFigures fc = HoldoutFiguresOf(learning.imu.t_s, learning.DeadReckoningYawSeries(),
                                             learning.imu.t_s, learning.forward_velocity.speed_mps,
                                             result.closed_form, course, split_s, options);
  const HoldoutFigures fo = HoldoutFiguresOf(
      o.t_s, signal::Unwrap(Map(o.t_s, [&](double t) { return joint.YawAt(t); })),
      joint.keyframe_time_s, joint.speed_mps, result.optimised, course, split_s, options);
  // The GPS-free heading of each side over the same part, for scale: the complementary filter
  // and the yaw smoother (gyro + magnetometer, no GPS in either).
  const HoldoutTrack none;
  const HoldoutFigures yc = HoldoutFiguresOf(learning.imu.t_s, learning.complementary.yaw_enu_rad,
                                             {}, {}, none, course, split_s, options);
  const HoldoutFigures yo =
      HoldoutFiguresOf(o.t_s, signal::Unwrap(Map(o.t_s, [&](double t) { return o.yaw.YawAt(t); })),
                       {}, {}, none, course, split_s, options);

  ComparisonTable& table = result.table;
  table.Add("holdout", "heading_rms", "deg", fc.heading_rms_deg, fo.heading_rms_deg);
  table.Add("holdout", "heading_fused_rms", "deg", yc.heading_rms_deg, yo.heading_rms_deg);
  table.Add("holdout", "speed_rmse", "m/s", fc.speed_rmse_mps, fo.speed_rmse_mps);
  table.Add("holdout", "position_rms", "m", fc.position_rms_m, fo.position_rms_m);
  for (std::size_t h = 0; h < fc.drift.horizons_s.size(); ++h) {
    table.Add("holdout", "error_at_" + Number(fc.drift.horizons_s[h]) + "s", "m",
              fc.drift.error_m[h], fo.drift.error_m[h]);
  }
  table.Add("holdout", "final_error", "m", fc.drift.final_error_m, fo.drift.final_error_m);
  table.Add("holdout", "final_error_percent", "%", fc.drift.final_error_percent,
            fo.drift.final_error_percent);
  if (!fc.drift.horizons_s.empty()) {
    table.Add("holdout", "error_at_" + Number(fc.drift.horizons_s.back()) + "s_percent", "%",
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
      opt_truth, o.t_s, signal::Unwrap(Map(o.t_s, [&](double t) { return joint.YawAt(t); })),
      Map(o.t_s,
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
      opt_truth, o.t_s, {}, {}, Map(o.t_s, [&](double t) { return joint.PositionAt(t).x(); }),
      Map(o.t_s, [&](double t) { return joint.PositionAt(t).y(); }));
  table.Add("truth", "holdout_position_rms", "m", pc.position_rms_m, po.position_rms_m);
  return result;
}

}  // namespace nav::pipeline
