#include "nav/closed_form/magnetometer.h"

#include <cmath>
#include <limits>

#include "nav/core/drive.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {

HardIronResult HardIron(const std::vector<double>& mag_x_tesla,
                        const std::vector<double>& mag_y_tesla) {
  HardIronResult out;
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_min = x_min, y_max = -x_min;
  for (std::size_t k = 0; k < mag_x_tesla.size(); ++k) {
    const double x = mag_x_tesla[k], y = mag_y_tesla[k];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    y_min = std::min(y_min, y);
    y_max = std::max(y_max, y);
    ++out.samples_used;
  }
  if (out.samples_used == 0) throw Error("hard-iron calibration: no finite magnetometer sample");
  out.x_min_tesla = x_min;
  out.x_max_tesla = x_max;
  out.y_min_tesla = y_min;
  out.y_max_tesla = y_max;
  // C = (max + min) / 2 per axis.
  out.center_x_tesla = 0.5 * (x_max + x_min);
  out.center_y_tesla = 0.5 * (y_max + y_min);
  out.x_tesla.resize(mag_x_tesla.size());
  out.y_tesla.resize(mag_y_tesla.size());
  for (std::size_t k = 0; k < mag_x_tesla.size(); ++k) {
    out.x_tesla[k] = mag_x_tesla[k] - out.center_x_tesla;
    out.y_tesla[k] = mag_y_tesla[k] - out.center_y_tesla;
  }
  return out;
}

SoftIronResult SoftIron(const std::vector<double>& x_tesla, const std::vector<double>& y_tesla,
                        const SoftIronOptions& options) {
  SoftIronResult out;
  double r_max = -1.0, r_min = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < x_tesla.size(); ++k) {
    const double r = std::hypot(x_tesla[k], y_tesla[k]);
    if (!std::isfinite(r)) continue;
    if (r > r_max) {
      r_max = r;
      out.farthest_index = k;
    }
    if (r < r_min) {
      r_min = r;
      out.nearest_index = k;
    }
  }
  if (r_max < 0.0) throw Error("soft-iron calibration: no finite magnetometer sample");
  if (!(r_min > 0.0)) throw Error("soft-iron calibration: the minor radius is zero");
  out.major_radius_tesla = r_max;
  out.minor_radius_tesla = r_min;
  const double xf = x_tesla[out.farthest_index], yf = y_tesla[out.farthest_index];
  // Report: theta = asin(y / r) of the farthest point; atan2(y, x) is its true angle.
  out.theta_rad =
      options.angle_rule == SoftIronAngleRule::kAsin ? std::asin(yf / r_max) : std::atan2(yf, xf);
  out.sigma = r_max / r_min;  // sigma = a / b
  MagCalibration calibration;
  calibration.theta_rad = out.theta_rad;
  calibration.sigma = out.sigma;
  calibration.rotate_back = options.rotate_back;
  calibration.ApplyAll(x_tesla, y_tesla, &out.x_tesla, &out.y_tesla);
  return out;
}

namespace {

// m' = B S R(theta) (m - C) with c = cos theta, s = sin theta.
inline void ApplyMap(const MagCalibration& m, double c, double s, double x_tesla, double y_tesla,
                     double* x_out, double* y_out) {
  const double center_x_tesla = m.center_x_tesla, center_y_tesla = m.center_y_tesla;
  const double sigma = m.sigma;
  const bool rotate_back = m.rotate_back;
  const double x0 = x_tesla - center_x_tesla, y0 = y_tesla - center_y_tesla;
  // R(theta) = [cos sin; -sin cos] turns the major axis (at angle theta) onto x.
  const double xr = c * x0 + s * y0;
  const double yr = sigma * (-s * x0 + c * y0);  // S = diag(1, sigma)
  if (rotate_back) {
    // R(theta)^T = [cos -sin; sin cos]
    *x_out = c * xr - s * yr;
    *y_out = s * xr + c * yr;
  } else {
    *x_out = xr;
    *y_out = yr;
  }
}

}  // namespace

void MagCalibration::Apply(double x_tesla, double y_tesla, double* x_out, double* y_out) const {
  ApplyMap(*this, std::cos(theta_rad), std::sin(theta_rad), x_tesla, y_tesla, x_out, y_out);
}

void MagCalibration::ApplyAll(const std::vector<double>& x_tesla,
                              const std::vector<double>& y_tesla, std::vector<double>* x_out,
                              std::vector<double>* y_out) const {
  const double c = std::cos(theta_rad), s = std::sin(theta_rad);
  x_out->resize(x_tesla.size());
  y_out->resize(x_tesla.size());
  for (std::size_t k = 0; k < x_tesla.size(); ++k) {
    ApplyMap(*this, c, s, x_tesla[k], y_tesla[k], &(*x_out)[k], &(*y_out)[k]);
  }
}

MagCalibration MakeCalibration(const HardIronResult& hard, const SoftIronResult& soft,
                               const SoftIronOptions& options) {
  MagCalibration calibration;
  calibration.center_x_tesla = hard.center_x_tesla;
  calibration.center_y_tesla = hard.center_y_tesla;
  calibration.theta_rad = soft.theta_rad;
  calibration.sigma = soft.sigma;
  calibration.rotate_back = options.rotate_back;
  return calibration;
}

MagCalibrationResult CalibrateMagnetometer(const std::vector<double>& mag_x_tesla,
                                           const std::vector<double>& mag_y_tesla,
                                           const SoftIronOptions& options) {
  MagCalibrationResult out;
  out.hard_iron = HardIron(mag_x_tesla, mag_y_tesla);
  out.soft_iron = SoftIron(out.hard_iron.x_tesla, out.hard_iron.y_tesla, options);
  out.calibration = MakeCalibration(out.hard_iron, out.soft_iron, options);
  return out;
}

void MagnetometerYaw(const std::vector<double>& mag_x_tesla, const std::vector<double>& mag_y_tesla,
                     const MagCalibration& calibration, MagYawResult* out_ptr) {
  const std::size_t n = mag_x_tesla.size();
  MagYawResult& out = *out_ptr;
  out.raw_yaw_enu_rad.resize(n);
  out.calibrated_yaw_enu_rad.resize(n);
  out.calibrated_x_tesla.resize(n);
  out.calibrated_y_tesla.resize(n);
  const double c = std::cos(calibration.theta_rad), s = std::sin(calibration.theta_rad);
  signal::Unwrapper raw, calibrated;
  // One pass: calibrate, yaw = atan2(m_x, m_y), unwrap.
  for (std::size_t k = 0; k < n; ++k) {
    double x = 0.0, y = 0.0;
    ApplyMap(calibration, c, s, mag_x_tesla[k], mag_y_tesla[k], &x, &y);
    out.calibrated_x_tesla[k] = x;
    out.calibrated_y_tesla[k] = y;
    out.raw_yaw_enu_rad[k] = raw.Next(MagneticYawEnu(mag_x_tesla[k], mag_y_tesla[k]));
    out.calibrated_yaw_enu_rad[k] = calibrated.Next(MagneticYawEnu(x, y));
  }
}

MagYawResult MagnetometerYaw(const std::vector<double>& mag_x_tesla,
                             const std::vector<double>& mag_y_tesla,
                             const MagCalibration& calibration) {
  MagYawResult out;
  MagnetometerYaw(mag_x_tesla, mag_y_tesla, calibration, &out);
  return out;
}

std::vector<double> HorizontalMagnitude(const std::vector<double>& x_tesla,
                                        const std::vector<double>& y_tesla) {
  std::vector<double> out(x_tesla.size());
  for (std::size_t k = 0; k < x_tesla.size(); ++k) out[k] = std::hypot(x_tesla[k], y_tesla[k]);
  return out;
}

}  // namespace nav::closed_form
