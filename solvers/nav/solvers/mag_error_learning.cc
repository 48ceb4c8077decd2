#include "nav/solvers/mag_error_learning.h"

#include <algorithm>
#include <cmath>

#include "nav/core/error.h"

namespace nav::solvers {

MagErrorFit FitMagErrorFromJoint(const JointSmootherResult& joint,
                                 const JointSmootherOptions& options,
                                 const MagErrorFitSettings& settings) {
  std::vector<double> time_s, error_rad;
  if (options.solve.gps_mode == GpsMode::kNone || joint.gps_factors == 0) return {};
  for (std::size_t i = 0; i < joint.keyframe_time_s.size(); ++i) {
    const double t = joint.keyframe_time_s[i];
    const bool withheld =
        options.solve.gps_mode == GpsMode::kOutages &&
        std::any_of(options.solve.outages.begin(), options.solve.outages.end(),
                    [&](const TimeWindow& w) { return t >= w.start_s && t <= w.end_s; });
    time_s.push_back(t);
    error_rad.push_back(withheld || i >= joint.mag_heading_residual_rad.size()
                            ? std::numeric_limits<double>::quiet_NaN()
                            : joint.mag_heading_residual_rad[i]);
  }
  return FitMagErrorModel(time_s, error_rad, settings);
}

MagErrorFit FitMagErrorFromGyro(const std::vector<double>& time_s,
                                const std::vector<double>& gyro_z_radps,
                                const std::vector<double>& mag_yaw_enu_rad, int stride,
                                MagErrorFitSettings settings) {
  if (stride < 1) throw Error("magnetometer error fit: the stride must be at least 1");
  const std::vector<double> error = MagAgainstGyro(time_s, gyro_z_radps, mag_yaw_enu_rad);
  std::vector<double> t, e;
  for (std::size_t k = 0; k < time_s.size(); k += static_cast<std::size_t>(stride)) {
    t.push_back(time_s[k]);
    e.push_back(error[k]);
  }
  settings.drift = true;
  return FitMagErrorModel(t, e, settings);
}

bool MagErrorModelNeeded(const MagErrorFit& fit, double factor_sigma_rad, double min_ratio) {
  return fit.ok() && fit.sigma_rad > min_ratio * factor_sigma_rad;
}

}  // namespace nav::solvers
