#include "nav/closed_form/heading.h"

#include <cmath>

#include "nav/core/drive.h"
#include "nav/core/error.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {

std::vector<double> GyroYaw(const std::vector<double>& t_s, const std::vector<double>& gyro_z_radps,
                            double initial_yaw_rad) {
  return signal::CumulativeTrapezoid(t_s, gyro_z_radps, initial_yaw_rad);
}

void GyroYaw(const std::vector<double>& t_s, const std::vector<double>& gyro_z_radps,
             double initial_yaw_rad, std::vector<double>* out) {
  signal::CumulativeTrapezoid(t_s, gyro_z_radps, initial_yaw_rad, out);
}

void ComplementaryFilter(const std::vector<double>& t_s, const std::vector<double>& yaw_gyro_rad,
                         const std::vector<double>& yaw_mag_rad,
                         const ComplementaryOptions& options, ComplementaryResult* out_ptr) {
  const std::size_t n = t_s.size();
  ComplementaryResult& out = *out_ptr;
  out.yaw_enu_rad.resize(n);
  out.gyro_part_rad.resize(n);
  out.mag_part_rad.resize(n);
  if (n == 0) return;
  if (options.mode == ComplementaryMode::kReportBlend) {
    if (!(options.alpha >= 0.0 && options.alpha <= 1.0)) {
      throw Error("complementary filter: alpha must lie in [0, 1]");
    }
    for (std::size_t k = 0; k < n; ++k) {
      const bool mag_ok = std::isfinite(yaw_mag_rad[k]);
      out.gyro_part_rad[k] = options.alpha * yaw_gyro_rad[k];
      out.mag_part_rad[k] = mag_ok ? (1.0 - options.alpha) * yaw_mag_rad[k] : kNaN;
      // CF = alpha * yaw_gyro + (1 - alpha) * yaw_mag
      out.yaw_enu_rad[k] = mag_ok ? out.gyro_part_rad[k] + out.mag_part_rad[k] : yaw_gyro_rad[k];
    }
    return;
  }
  if (!(options.cutoff_hz > 0.0)) throw Error("complementary filter: cutoff must be positive");
  const double tau = signal::TimeConstantFromCutoff(options.cutoff_hz);
  // Start on the magnetometer when it has a value (the low-pass' initial state), else the gyro.
  double cf = std::isfinite(yaw_mag_rad[0]) ? yaw_mag_rad[0] : yaw_gyro_rad[0];
  double hp = 0.0;
  out.yaw_enu_rad[0] = cf;
  out.gyro_part_rad[0] = hp;
  out.mag_part_rad[0] = cf;
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = t_s[k] - t_s[k - 1];
    const double b = tau / (tau + dt);
    const double gyro_step = yaw_gyro_rad[k] - yaw_gyro_rad[k - 1];
    // CF_k = b (CF_{k-1} + dg) + (1 - b) m_k; without a magnetometer value CF_k = CF_{k-1} + dg.
    cf = std::isfinite(yaw_mag_rad[k]) ? b * (cf + gyro_step) + (1.0 - b) * yaw_mag_rad[k]
                                       : cf + gyro_step;
    hp = b * (hp + gyro_step);  // HP_tau(yaw_gyro); the low-passed magnetometer part is CF - HP
    out.yaw_enu_rad[k] = cf;
    out.gyro_part_rad[k] = hp;
    out.mag_part_rad[k] = cf - hp;
  }
}

ComplementaryResult ComplementaryFilter(const std::vector<double>& t_s,
                                        const std::vector<double>& yaw_gyro_rad,
                                        const std::vector<double>& yaw_mag_rad,
                                        const ComplementaryOptions& options) {
  ComplementaryResult out;
  ComplementaryFilter(t_s, yaw_gyro_rad, yaw_mag_rad, options, &out);
  return out;
}

}  // namespace nav::closed_form
