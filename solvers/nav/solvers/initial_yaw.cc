#include "nav/solvers/initial_yaw.h"

#include <algorithm>
#include <cmath>

#include "nav/core/error.h"
#include "nav/solvers/angle.h"

namespace nav::solvers {

std::vector<double> InitialYawGuess(const std::vector<double>& mag_yaw_rad,
                                    const std::vector<double>& rate_sum_rad,
                                    const std::vector<double>& interval_s, double offset_rad,
                                    double time_constant_s) {
  const std::size_t count = mag_yaw_rad.size();
  if (count == 0) return {};
  if (rate_sum_rad.size() + 1 < count || interval_s.size() + 1 < count) {
    throw Error("initial yaw guess: fewer keyframe intervals than keyframes - 1");
  }
  std::vector<double> yaw(count, 0.0);
  const auto first = std::find_if(mag_yaw_rad.begin(), mag_yaw_rad.end(),
                                  [](double m) { return std::isfinite(m); });
  if (first != mag_yaw_rad.end()) yaw[0] = NormalizeAngle(*first + offset_rad);
  for (std::size_t i = 0; i + 1 < count; ++i) {
    const double predicted = yaw[i] + rate_sum_rad[i];
    const double mag = mag_yaw_rad[i + 1];
    const double gain = std::min(0.5, interval_s[i] / (time_constant_s + interval_s[i]));
    yaw[i + 1] = NormalizeAngle(
        std::isfinite(mag) ? predicted + gain * NormalizeAngle(mag + offset_rad - predicted)
                           : predicted);
  }
  return yaw;
}

}  // namespace nav::solvers
