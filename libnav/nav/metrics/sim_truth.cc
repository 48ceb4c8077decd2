#include "nav/metrics/sim_truth.h"

#include <Eigen/SVD>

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

}  // namespace nav::metrics
