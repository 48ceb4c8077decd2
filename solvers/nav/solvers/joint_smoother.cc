// The joint smoother: the input's and options' checks, SmoothDrive (the problem's parts in
// order, joint_problem.h), WithGlobalsHeld and the result's accessors and interpolations.
#include "nav/solvers/joint_smoother.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "nav/core/error.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/joint_problem.h"

namespace nav::solvers {
namespace {

void CheckSeries(const JointSmootherInput& input) {
  const std::size_t n = input.time_s.size();
  if (n < 2) throw Error("joint smoother needs at least 2 IMU samples");
  if (input.gyro_z_radps.size() != n || input.forward_accel_mps2.size() != n ||
      input.mag_yaw_enu_rad.size() != n ||
      (!input.stationary.empty() && input.stationary.size() != n)) {
    throw Error("joint smoother: the IMU series differ in length");
  }
  for (const auto* series : {&input.lateral_accel_mps2, &input.gyro_x_radps, &input.gyro_y_radps}) {
    if (!series->empty() && series->size() != n) {
      throw Error(
          "joint smoother: an optional IMU series (lateral accel, gyro x/y) differs in length");
    }
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(input.time_s[k] > input.time_s[k - 1])) {
      throw Error("joint smoother: IMU times must increase (sample " + std::to_string(k) + ")");
    }
  }
}

void CheckOptions(const JointSmootherOptions& options) {
  if (options.keyframe_stride < 1) throw Error("keyframe stride must be at least 1");
  const JointImuNoise& imu = options.imu;
  const JointGlobalPriors& globals = options.globals;
  RequirePositive(imu.motion_noise_density_m_per_sqrt_s, "motion model noise density");
  RequirePositive(imu.gyro_bias_prior_sigma_radps, "gyro bias prior sigma");
  RequirePositive(imu.accel_bias_prior_sigma_mps2, "accel bias prior sigma");
  RequirePositive(options.gps.sigma_m, "GPS sigma");
  RequirePositive(imu.zero_speed_sigma_mps, "zero-speed sigma");
  RequirePositive(imu.gravity_mps2, "gravity");
  RequirePositive(imu.lateral_accel_noise_density_mps2_per_sqrt_hz, "lateral accel noise density");
  RequirePositive(imu.tilt_gyro_noise_density_radps_per_sqrt_hz, "tilt gyro noise density");
  RequirePositive(globals.road_tilt_sigma_rad, "road tilt sigma");
  RequirePositive(globals.lever_arm_prior_sigma_m, "lever arm prior sigma");
  RequirePositive(globals.mount_yaw_prior_sigma_rad, "mounting yaw prior sigma");
  RequirePositive(globals.lateral_bias_prior_sigma_mps2, "lateral bias prior sigma");
  RequirePositive(globals.tilt_gyro_bias_prior_sigma_radps, "tilt gyro bias prior sigma");
  RequirePositive(options.gps.delay_prior_sigma_s, "GPS delay prior sigma");
  RequirePositive(options.mag.tilt_gain_prior_sigma, "magnetic tilt gain prior sigma");
  RequirePositive(globals.gyro_scale_prior_sigma, "gyro scale prior sigma");
  RequirePositive(options.mag.deviation_prior_sigma_rad, "magnetic deviation prior sigma");
  CheckMagErrorModel(options.mag.error);
  if (options.covariance.position_stride < 0) {
    throw Error("position covariance stride must be 0 (none) or positive");
  }
  if (options.covariance.position_max_blocks < 1) {
    throw Error("position covariance max blocks must be at least 1");
  }
  // GPS error states: bias_sigma_m 0 (off) or positive with a positive correlation time.
  if (options.gps.bias_sigma_m != 0.0) {
    RequirePositive(options.gps.bias_sigma_m, "GPS bias sigma (0: no GPS error states)");
    RequirePositive(options.gps.bias_tau_s, "GPS bias correlation time");
  }
}

// Drive-only magnetometer calibration (mag.estimate_calibration): the raw series and the initial
// guess.
void CheckMagCalibrationInput(const JointSmootherInput& input,
                              const JointSmootherOptions& options) {
  const JointMagModel& mag = options.mag;
  if (!mag.estimate_calibration) return;
  if (input.mag_xy_tesla.size() != input.time_s.size()) {
    throw Error(
        "joint smoother: estimating the magnetometer calibration needs the raw horizontal "
        "magnetometer series (mag_xy_tesla) at every IMU sample");
  }
  const MagCalibration2d& initial = mag.calibration_initial;
  if (!(initial.field_tesla > 0.0) || !initial.hard_iron_tesla.allFinite()) {
    throw Error(
        "joint smoother: the initial magnetometer calibration needs a positive field magnitude");
  }
  SoftIronShape2d(initial.soft_iron);  // throws unless SPD
  RequirePositive(mag.hard_iron_prior_sigma_fraction, "magnetometer hard-iron prior sigma");
  RequirePositive(mag.soft_iron_prior_sigma, "magnetometer soft-iron prior sigma");
  RequirePositive(mag.hard_iron_tolerance_fraction, "magnetometer hard-iron tolerance");
  RequirePositive(mag.soft_iron_tolerance, "magnetometer soft-iron tolerance");
}

// The problem's parts in order: the factors (their order is the residual blocks', on which the
// solution's bits depend), the priors, the held blocks, the warm start, the solve, the result.
JointSmootherResult Smooth(const JointSmootherInput& input, const JointSmootherOptions& options,
                           const JointSmootherResult* start) {
  CheckSeries(input);
  CheckOptions(options);
  CheckMagCalibrationInput(input, options);
  joint::JointProblem problem(input, options, start);
  problem.AddKeyframeFactors();
  problem.AddMagCalibrationFactors();
  problem.AddGpsFactors();
  problem.AddPriors();
  problem.HoldUnobservable();
  problem.WarmStart();
  problem.HoldOutsideFreeWindows();
  ceres::Solver::Summary summary;
  problem.Solve(&summary);
  return problem.Extract(std::move(summary));
}

// Linear interpolation of `values` at `times` (clamped), or NaN without values.
template <typename Value>
Value Interpolated(const std::vector<double>& times, const std::vector<Value>& values, double t,
                   const Value& none) {
  if (times.empty()) return none;
  const std::size_t i = joint::IntervalOf(times, t);
  if (i == std::string::npos) return t < times.front() ? values.front() : values.back();
  const double w = (t - times[i]) / (times[i + 1] - times[i]);
  return (1.0 - w) * values[i] + w * values[i + 1];
}

}  // namespace

std::vector<JointGlobalEstimate> JointGlobalTable() {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::pair<const char*, const char*> table[] = {
      {"heading_offset", "rad"},       {"lever_arm_x_c", "m"},     {"mount_yaw", "rad"},
      {"lateral_accel_bias", "m/s^2"}, {"mount_pitch", "rad"},     {"mount_roll", "rad"},
      {"gyro_x_bias", "rad/s"},        {"gyro_y_bias", "rad/s"},   {"gps_latency", "s"},
      {"mag_tilt_gain", "-"},          {"gyro_z_scale", "-"},      {"mag_deviation_b", "rad"},
      {"mag_deviation_c", "rad"},      {"mag_deviation_d", "rad"}, {"mag_deviation_e", "rad"}};
  std::vector<JointGlobalEstimate> globals;
  for (const auto& [name, unit] : table)
    globals.push_back({name, unit, 0.0, kNaN, kNaN, kNaN, false});
  return globals;
}

const JointGlobalEstimate& JointSmootherResult::GlobalEstimate(JointGlobal global) const {
  const auto index = static_cast<std::size_t>(global);
  if (index >= globals.size()) {
    throw Error("joint smoother result: no global " + std::to_string(index) + " (of " +
                std::to_string(globals.size()) +
                "; the calibration's need mag.estimate_calibration)");
  }
  return globals[index];
}

JointGlobalEstimate& JointSmootherResult::GlobalEstimate(JointGlobal global) {
  return const_cast<JointGlobalEstimate&>(std::as_const(*this).GlobalEstimate(global));
}

Eigen::Vector4d JointSmootherResult::MagDeviation() const {
  return {Global(JointGlobal::kMagDeviationB), Global(JointGlobal::kMagDeviationC),
          Global(JointGlobal::kMagDeviationD), Global(JointGlobal::kMagDeviationE)};
}

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options) {
  return Smooth(input, options, nullptr);
}

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options,
                                const JointSmootherResult& start) {
  return Smooth(input, options, &start);
}

JointSmootherOptions WithGlobalsHeld(JointSmootherOptions options,
                                     const JointSmootherResult& learned) {
  using G = JointGlobal;
  JointGlobalPriors& globals = options.globals;
  globals.heading_offset_initial_rad = learned.Global(G::kHeadingOffset);
  globals.lever_arm_initial_m = learned.Global(G::kLeverArm);
  globals.mount_yaw_initial_rad = learned.Global(G::kMountYaw);
  globals.lateral_bias_initial_mps2 = learned.Global(G::kLateralAccelBias);
  globals.mount_tilt_initial_rad = {learned.Global(G::kMountPitch), learned.Global(G::kMountRoll)};
  globals.tilt_gyro_bias_initial_radps = {learned.Global(G::kGyroXBias),
                                          learned.Global(G::kGyroYBias)};
  globals.gyro_scale_initial = learned.Global(G::kGyroZScale);
  options.gps.latency_s = learned.Global(G::kGpsLatency);
  options.gps.estimate_delay = false;
  options.mag.tilt_gain_initial = learned.Global(G::kMagTiltGain);
  options.mag.deviation_initial = learned.MagDeviation();
  options.solve.hold_globals = true;
  if (options.mag.estimate_calibration && learned.mag_calibration.field_tesla > 0.0) {
    options.mag.calibration_initial = learned.mag_calibration;
  }
  if (learned.mag_error.On()) {
    options.mag.error = learned.mag_error;  // the magnetometer keeps its learned weight
  } else if (std::isfinite(learned.mag_heading_scatter_rad)) {
    options.mag.heading_noise_density_rad_per_sqrt_hz =
        std::max(options.mag.heading_noise_density_rad_per_sqrt_hz,
                 learned.mag_heading_scatter_rad * std::sqrt(options.mag.sample_interval_s));
  }
  return options;
}

Eigen::Vector2d JointSmootherResult::PositionAt(double time_s) const {
  return Interpolated(keyframe_time_s, position_enu_m, time_s,
                      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()).eval());
}

Eigen::Vector2d JointSmootherResult::PositionReportedAt(double fix_stamp_s) const {
  return PositionAt(fix_stamp_s - Global(JointGlobal::kGpsLatency));
}

Eigen::Vector2d JointSmootherResult::GpsBiasAt(double fix_stamp_s) const {
  if (gps_bias_stamp_s.empty()) return Eigen::Vector2d::Zero();
  const std::size_t j = joint::IntervalOf(gps_bias_stamp_s, fix_stamp_s);
  if (j == std::string::npos) {
    const bool before = fix_stamp_s < gps_bias_stamp_s.front();
    const double dt =
        before ? gps_bias_stamp_s.front() - fix_stamp_s : fix_stamp_s - gps_bias_stamp_s.back();
    return std::exp(-dt / gps_bias_tau_s) *
           (before ? gps_bias_enu_m.front() : gps_bias_enu_m.back());
  }
  const double w =
      (fix_stamp_s - gps_bias_stamp_s[j]) / (gps_bias_stamp_s[j + 1] - gps_bias_stamp_s[j]);
  return (1.0 - w) * gps_bias_enu_m[j] + w * gps_bias_enu_m[j + 1];
}

Eigen::Vector2d JointSmootherResult::GpsReadingAt(double fix_stamp_s) const {
  return PositionReportedAt(fix_stamp_s) + GpsBiasAt(fix_stamp_s);
}

Eigen::Vector2d JointSmootherResult::GpsFixResidual(const PlanarGpsFix& fix) const {
  return GpsReadingAt(fix.time_s) - fix.enu_m;
}

double JointSmootherResult::YawAt(double time_s) const {
  if (keyframe_time_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t i = joint::IntervalOf(keyframe_time_s, time_s);
  if (i == std::string::npos) {
    return time_s < keyframe_time_s.front() ? yaw_enu_rad.front() : yaw_enu_rad.back();
  }
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return NormalizeAngle(yaw_enu_rad[i] + w * NormalizeAngle(yaw_enu_rad[i + 1] - yaw_enu_rad[i]));
}

}  // namespace nav::solvers
