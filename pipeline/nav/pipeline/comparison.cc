#include "nav/pipeline/comparison.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <thread>

#include <Eigen/SVD>

#include "nav/core/strings.h"
#include "nav/core/units.h"
#include "nav/metrics/sim_truth.h"
#include "nav/pipeline/compared_series.h"
#include "nav/pipeline/outage_estimator.h"
#include "nav/signal/signal.h"

namespace nav::pipeline {

namespace {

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
    w_closed = std::max(w_closed, Significant(r.closed_form).size());
  }
  std::ostringstream s;
  s << Pad("group", w_group) << "  " << Pad("metric", w_metric) << "  " << Pad("unit", w_unit)
    << "  " << Pad("closed_form", w_closed) << "  optimised\n";
  for (const ComparisonRow& r : rows) {
    s << Pad(r.group, w_group) << "  " << Pad(r.metric, w_metric) << "  " << Pad(r.unit, w_unit)
      << "  " << Pad(Significant(r.closed_form), w_closed) << "  " << Significant(r.optimised)
      << '\n';
  }
  return s.str();
}

std::string ComparisonTable::ToMarkdown() const {
  std::ostringstream s;
  s << "| group | metric | unit | closed-form | optimised |\n|---|---|---|---:|---:|\n";
  for (const ComparisonRow& r : rows) {
    s << "| " << r.group << " | " << r.metric << " | " << r.unit << " | "
      << Significant(r.closed_form) << " | " << Significant(r.optimised) << " |\n";
  }
  return s.str();
}

namespace {

using closed_form::ClosedFormResult;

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
      SampledAt(o.t_s,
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
  joint_options.solve.gps_mode = solvers::GpsMode::kOutages;
  joint_options.solve.outages = {{start, o.t_s.back() + 1.0}};
  joint_options.covariance.compute = false;
  // Warm-started from the all-GPS solve. Each fix against the position at the time it measured:
  // the smoother's model of a fix stamped t is p(t - d), d its GPS time offset (learned, held
  // above), so the estimate is taken as the GPS would report it (solvers::PositionReportedAt).
  // Without this a d of 0.5 s costs 2 m at 4 m/s (patel-avish's circles).
  const solvers::JointSmootherResult joint = SmoothDrive(o.JointInput(), joint_options, o.joint);
  const Series2d p = JointPositions(joint, o.t_s, PositionReference::kGps);
  const GpsSeries ref = OptimisedGps(o);
  const metrics::DriftMetrics optimised = metrics::DriftAgainstReference(
      o.t_s, p.east_m, p.north_m, ref.t_s, ref.east_m, ref.north_m, start, options);
  for (std::size_t h = 0; h < closed.horizons_s.size(); ++h) {
    table.Add("dead_reckoning", "error_at_" + Significant(closed.horizons_s[h]) + "s", "m",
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
  const GpsSeries ref = OptimisedGps(o);
  const auto optimised = metrics::OutageErrors(
      ref.t_s, ref.east_m, ref.north_m, JointOutageEstimator(o, options, ref.t_s.front()), options);
  for (std::size_t i = 0; i < closed.size() && i < optimised.size(); ++i) {
    const std::string name = "outage_" + Significant(closed[i].duration_s) + "s";
    table.Add("gps_outage", name + "_count", "-", static_cast<double>(closed[i].outages),
              static_cast<double>(optimised[i].outages));
    table.Add("gps_outage", name + "_mean", "m", closed[i].mean_error_m, optimised[i].mean_error_m);
    table.Add("gps_outage", name + "_max", "m", closed[i].max_error_m, optimised[i].max_error_m);
  }
}

// On the closed-form's circles arrays: CV of the calibrated horizontal magnitude and the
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
                                 o.joint_options.imu.gravity_mps2 * std::sin(pitch));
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
// the keyframes with a covariance: the share of e inside the 95 % ellipse (e^T P^-1 e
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
    const double det = p(0, 0) * p(1, 1) - p(0, 1) * p(1, 0);  // e^T P^-1 e by the 2x2 inverse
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

// The truth positions in the closed-form's frame (UTM about its first fix) and in the optimised
// one's (ENU about its first fix).
void AddTruth(ComparisonTable& table, const ClosedFormResult& c, const OptimiseResult& o,
              const sim::Truth& truth) {
  const sim::TruthConstants& k = truth.constants;
  const double field = k.earth_field_enu_tesla.norm();
  // What a 2D fit of the horizontal components can determine on level circles: with the case
  // reading m = S M^T R_z(psi)^T f + h (M the mount, case -> vehicle), the centre of the ellipse
  // is (h + S M^T (0, 0, f_up))_xy and its shape the map (S M^T)_xy,xy of the horizontal field.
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
          signal::Unwrap(SampledAt(o.t_s, [&](double t) { return o.yaw.YawAt(t); })));
  heading("full", c.DeadReckoningYawSeries(),
          signal::Unwrap(SampledAt(o.t_s, [&](double t) { return o.joint.YawAt(t); })));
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
  const GpsSeries ref = OptimisedGps(o);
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
               signal::Unwrap(SampledAt(o.t_s, [&](double t) { return o.yaw.YawAt(t); })),
               options.metrics.heading);
    AddHeading(table, c, "full", c.DeadReckoningYawSeries(), o.t_s,
               signal::Unwrap(SampledAt(o.t_s, [&](double t) { return o.joint.YawAt(t); })),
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

}  // namespace nav::pipeline
