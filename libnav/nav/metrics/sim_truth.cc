#include "nav/metrics/sim_truth.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "nav/core/frames.h"
#include "nav/signal/signal.h"
#include "nav/sim/imu_model.h"

namespace nav::metrics {

Truth TruthFromSimulation(const sim::Truth& truth, TimeNs t0_ns,
                          const Eigen::Vector2d& gps_offset_enu_m) {
  Truth out;
  const std::size_t n = truth.samples.size();
  out.t_s.reserve(n);
  out.yaw_enu_rad.reserve(n);
  out.speed_mps.reserve(n);
  out.east_m.reserve(n);
  out.north_m.reserve(n);
  for (const sim::TruthSample& s : truth.samples) {
    out.t_s.push_back(NanosToSeconds(s.time_ns - t0_ns));
    out.yaw_enu_rad.push_back(s.yaw_enu_rad);
    out.speed_mps.push_back(s.speed_mps);
    out.east_m.push_back(s.position_enu_m.x() - gps_offset_enu_m.x());
    out.north_m.push_back(s.position_enu_m.y() - gps_offset_enu_m.y());
  }
  return out;
}

std::vector<ConstantError> ClosedFormConstantErrors(const closed_form::ClosedFormResult& result,
                                                    const sim::Truth& truth) {
  const sim::TruthConstants& c = truth.constants;
  // The horizontal circle maps to an ellipse with semi-axes proportional to the singular values of
  // the soft-iron matrix' horizontal block: its axis ratio is the true sigma.
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(c.soft_iron.topLeftCorner<2, 2>());
  const double sigma_true = svd.singularValues()(0) / svd.singularValues()(1);
  return {
      {"soft_iron_sigma", "-", result.calibration.calibration.sigma, sigma_true},
      {"hard_iron_x", "T", result.calibration.calibration.center_x_tesla, c.hard_iron_tesla.x()},
      {"hard_iron_y", "T", result.calibration.calibration.center_y_tesla, c.hard_iron_tesla.y()},
      {"x_c_mean", "m", result.lever_arm.x_c_m, c.lever_arm_m.x()},
      {"x_c_least_squares", "m", result.lever_arm.least_squares_m, c.lever_arm_m.x()},
      {"mean_pitch", "rad", result.forward_velocity.mean_pitch_rad, c.mount_pitch_rad},
  };
}

Eigen::Matrix3d VehicleToEnu(const sim::TruthSample& sample) {
  return sim::MountRotation(sample.roll_rad, sample.pitch_rad, sample.yaw_enu_rad);
}

AccelBiasTruth AccelBiasTruthSeries(const sim::Truth& truth, TimeNs t0_ns) {
  const sim::TruthConstants& c = truth.constants;
  AccelBiasTruth out;
  for (const sim::TruthSample& s : truth.samples) {
    out.t_s.push_back(NanosToSeconds(s.time_ns - t0_ns));
    out.bias_x_mps2.push_back(s.accel_bias_mps2.x());
    // g e_up . (R_v M e_x): the specific force of gravity along the case x axis.
    out.gravity_x_mps2.push_back(c.gravity_mps2 * (VehicleToEnu(s) * c.mount.col(0)).z());
  }
  return out;
}

double RmsErrorAtTruthTimes(const std::vector<double>& estimate_t_s,
                            const std::vector<double>& estimate,
                            const std::vector<double>& truth_t_s,
                            const std::vector<double>& truth) {
  const std::vector<double> at = signal::InterpolateAt(estimate_t_s, estimate, truth_t_s);
  std::vector<double> error(at.size());
  for (std::size_t i = 0; i < at.size(); ++i) error[i] = at[i] - truth[i];
  return signal::Rms(error);  // finite values only
}

HorizontalMagTruth TrueHorizontalCalibration(const sim::TruthConstants& constants) {
  const Eigen::Matrix3d map = constants.soft_iron * constants.mount.transpose();
  HorizontalMagTruth out;
  out.map = map.topLeftCorner<2, 2>();
  out.center_tesla = (constants.hard_iron_tesla +
                      map * Eigen::Vector3d(0.0, 0.0, constants.earth_field_enu_tesla.z()))
                         .head<2>();
  return out;
}

LevelMagSamples LevelMagnetometerSamples(const sim::Truth& truth, TimeNs t0_ns,
                                         const std::vector<double>& imu_t_s,
                                         const std::vector<Eigen::Vector2d>& mag_xy_tesla) {
  const sim::TruthConstants& c = truth.constants;
  const Eigen::Matrix3d map = c.soft_iron * c.mount.transpose();
  const HorizontalMagTruth cal = TrueHorizontalCalibration(c);
  const Eigen::Matrix2d inverse = cal.map.inverse();
  const Eigen::Vector3d& f = c.earth_field_enu_tesla;
  LevelMagSamples out;
  for (const sim::TruthSample& s : truth.samples) {
    const double t = NanosToSeconds(s.time_ns - t0_ns);
    const auto it = std::lower_bound(imu_t_s.begin(), imu_t_s.end(), t - 1e-6);
    if (it == imu_t_s.end() || std::abs(*it - t) > 1e-6) continue;
    const Eigen::Vector2d& m = mag_xy_tesla[static_cast<std::size_t>(it - imu_t_s.begin())];
    if (!m.allFinite()) continue;
    // m_level = m - S M^T (R_v^T - R_z^T) f: the tilt's share of the reading removed.
    const Eigen::Matrix3d yaw_only = sim::MountRotation(0.0, 0.0, s.yaw_enu_rad);
    const Eigen::Vector3d tilt_share =
        map * (VehicleToEnu(s).transpose() - yaw_only.transpose()) * f;
    const Eigen::Vector2d level = m - tilt_share.head<2>();
    const Eigen::Vector2d u = inverse * (level - cal.center_tesla);
    out.t_s.push_back(t);
    out.level_xy_tesla.push_back(level);
    out.true_calibration_yaw_enu_rad.push_back(MagneticYawEnu(u.x(), u.y()));
  }
  return out;
}

Truth TruthSamplesWhere(const Truth& truth, const std::function<bool(std::size_t)>& keep) {
  Truth out;
  for (std::size_t i = 0; i < truth.t_s.size(); ++i) {
    if (!keep(i)) continue;
    out.t_s.push_back(truth.t_s[i]);
    out.yaw_enu_rad.push_back(truth.yaw_enu_rad[i]);
    out.speed_mps.push_back(truth.speed_mps[i]);
    out.east_m.push_back(truth.east_m[i]);
    out.north_m.push_back(truth.north_m[i]);
  }
  return out;
}

Truth OutsideMagDisturbances(const Truth& truth, const sim::Truth& sim_truth) {
  return TruthSamplesWhere(truth, [&sim_truth](std::size_t i) {
    return i < sim_truth.samples.size() &&
           !(sim_truth.samples[i].mag_disturbance_tesla.norm() > 0.0);
  });
}

}  // namespace nav::metrics
