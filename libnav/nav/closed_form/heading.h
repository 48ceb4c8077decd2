// Report steps 4-5: gyro yaw (trapezoid integral of the yaw rate) and the complementary filter
// that blends it with the magnetometer yaw (figures 5-6).
#pragma once

#include <vector>

namespace nav::closed_form {

// ---- Step 4: gyro yaw --------------------------------------------------------------------------
// yaw_gyro(t_k) = yaw0 + sum_j (w_{j-1} + w_j)/2 (t_j - t_{j-1}),  w = gyro z [rad/s] (left turn
// positive, so the ENU yaw grows). yaw0 is the initial yaw [rad].
std::vector<double> GyroYaw(const std::vector<double>& t_s, const std::vector<double>& gyro_z_radps,
                            double initial_yaw_rad);
void GyroYaw(const std::vector<double>& t_s, const std::vector<double>& gyro_z_radps,
             double initial_yaw_rad, std::vector<double>* out);

// ---- Step 5: complementary filter --------------------------------------------------------------
enum class ComplementaryMode {
  // The report: CF = alpha * yaw_gyro + (1 - alpha) * yaw_mag, a fixed blend of the two series
  // (not a filter: the gyro's drift passes with weight alpha).
  kReportBlend,
  // A first-order complementary filter: CF = HP_tau(yaw_gyro) + LP_tau(yaw_mag) with one time
  // constant tau = 1 / (2 pi fc), evaluated as the recursion
  //   CF_k = b (CF_{k-1} + yaw_gyro_k - yaw_gyro_{k-1}) + (1 - b) yaw_mag_k,  b = tau/(tau + dt).
  kFirstOrder,
};

struct ComplementaryOptions {
  ComplementaryMode mode = ComplementaryMode::kReportBlend;
  double alpha = 0.8;       // report blend weight of the gyro yaw [-]
  double cutoff_hz = 0.01;  // first-order crossover frequency [Hz] (tau = 15.9 s)
};

struct ComplementaryResult {
  std::vector<double> yaw_enu_rad;
  // The two components as in figure 5: for kReportBlend alpha*gyro and (1-alpha)*mag; for
  // kFirstOrder the high-passed gyro yaw and the low-passed magnetometer yaw.
  std::vector<double> gyro_part_rad;
  std::vector<double> mag_part_rad;
};

// Both yaws unwrapped, on the same times. Where the magnetometer yaw is NaN the filter coasts on
// the gyro (first-order) or uses the gyro alone (blend).
ComplementaryResult ComplementaryFilter(const std::vector<double>& t_s,
                                        const std::vector<double>& yaw_gyro_rad,
                                        const std::vector<double>& yaw_mag_rad,
                                        const ComplementaryOptions& options);
void ComplementaryFilter(const std::vector<double>& t_s, const std::vector<double>& yaw_gyro_rad,
                         const std::vector<double>& yaw_mag_rad,
                         const ComplementaryOptions& options, ComplementaryResult* out);

}  // namespace nav::closed_form
