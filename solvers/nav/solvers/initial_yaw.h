// Initial yaw guess at keyframes for the yaw and joint smoothers (docs/solvers/low-rate-imu.md,
// "Low-rate IMU logs"): a complementary filter of the gyro increments and the magnetic yaw,
//   y_0 = the first finite magnetic yaw + offset (0 without any),
//   p_i = y_i + G_i,   y_{i+1} = wrap(p_i + k_i wrap(psi_mag_{i+1} + offset - p_i))   (p_i where
//   psi_mag_{i+1} is NaN),   k_i = min(1/2, T_i / (tau + T_i)),
// G_i = sum w dt over the keyframe interval, T_i its length, tau the time constant [s].
// Taking each keyframe's magnetic yaw as it is puts a disturbance burst's jumps into the guess:
// two keyframes more than 180 deg apart, which the wrapped gyro factor reads as a turn the other
// way round, and the solver spreads that 2 pi winding over tens of seconds (measured:
// docs/results.md, "Findings"). With k <= 1/2 consecutive guesses
// differ from the gyro increment by at most 90 deg.
#pragma once

#include <vector>

namespace nav::solvers {

// mag_yaw_rad per keyframe (NaN: none), rate_sum_rad and interval_s per keyframe interval (one
// fewer); returns the yaw per keyframe, wrapped to [-pi, pi).
std::vector<double> InitialYawGuess(const std::vector<double>& mag_yaw_rad,
                                    const std::vector<double>& rate_sum_rad,
                                    const std::vector<double>& interval_s, double offset_rad,
                                    double time_constant_s = 2.0);

}  // namespace nav::solvers
