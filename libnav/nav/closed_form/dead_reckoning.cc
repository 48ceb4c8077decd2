#include "nav/closed_form/dead_reckoning.h"

#include <algorithm>
#include <cmath>

#include "nav/core/units.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {

namespace {

// sin and cos of one angle. glibc's sincos shares sin's and cos's argument reduction and
// polynomials (the same results), computed once.
inline void SinCos(double angle_rad, double* sin_out, double* cos_out) {
#if defined(__GLIBC__)
  ::sincos(angle_rad, sin_out, cos_out);
#else
  *sin_out = std::sin(angle_rad);
  *cos_out = std::cos(angle_rad);
#endif
}

}  // namespace

void LateralCheck(const ImuArrays& imu, const std::vector<double>& speed_mps,
                  LateralResult* out_ptr) {
  LateralResult& out = *out_ptr;
  const std::size_t n = imu.size();
  out.omega_xdot_mps2.resize(n);
  if (n < 2) {
    out.omega_dot_radps2.assign(n, kNaN);  // as signal::Gradient
  } else {
    out.omega_dot_radps2.resize(n);
  }
  double sum2 = 0.0;
  std::size_t count = 0;
  // One pass: omega Xdot, d omega / dt (signal::GradientAt) and the RMS of y_obs - omega Xdot.
  for (std::size_t k = 0; k < n; ++k) {
    if (n >= 2) {
      out.omega_dot_radps2[k] = signal::GradientAt(imu.t_s.data(), imu.gyro_z_radps.data(), n, k);
    }
    out.omega_xdot_mps2[k] = imu.gyro_z_radps[k] * speed_mps[k];
    const double difference = imu.accel_y_mps2[k] - out.omega_xdot_mps2[k];
    if (!std::isfinite(difference)) continue;
    sum2 += difference * difference;
    ++count;
  }
  out.rms_difference_mps2 = count ? std::sqrt(sum2 / static_cast<double>(count)) : kNaN;
}

LateralResult LateralCheck(const ImuArrays& imu, const std::vector<double>& speed_mps) {
  LateralResult out;
  LateralCheck(imu, speed_mps, &out);
  return out;
}

void LeverArm(const ImuArrays& imu, const LateralResult& lateral, const LeverArmOptions& options,
              LeverArmResult* out_ptr) {
  LeverArmResult& out = *out_ptr;
  out.least_squares_m = kNaN;
  const std::size_t n = imu.size();
  out.x_c_samples_m.resize(n);
  out.median_scratch_m.clear();
  out.count = 0;
  double num = 0.0, den = 0.0, sum = 0.0, sum2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    out.x_c_samples_m[k] = kNaN;  // unless set below
    const double wdot = lateral.omega_dot_radps2[k];
    const double r = imu.accel_y_mps2[k] - lateral.omega_xdot_mps2[k];  // y_obs - omega Xdot
    if (!std::isfinite(wdot) || !std::isfinite(r)) continue;
    num += wdot * r;
    den += wdot * wdot;
    if (std::fabs(wdot) < options.min_abs_omega_dot_radps2) continue;
    const double xc = r / wdot;  // x_c = (y_obs - omega Xdot) / omegadot
    if (!std::isfinite(xc)) continue;
    out.x_c_samples_m[k] = xc;
    out.median_scratch_m.push_back(xc);  // the finite values, for the median
    sum += xc;
    sum2 += xc * xc;
    ++out.count;
  }
  out.x_c_m = sum / static_cast<double>(out.count);
  out.std_m =
      std::sqrt(std::max(0.0, sum2 / static_cast<double>(out.count) - out.x_c_m * out.x_c_m));
  if (out.count == 0) out.x_c_m = out.std_m = kNaN;
  out.median_m = signal::PercentileOfFiniteInPlace(&out.median_scratch_m, 50.0);
  if (den > 0.0) out.least_squares_m = num / den;
}

LeverArmResult LeverArm(const ImuArrays& imu, const LateralResult& lateral,
                        const LeverArmOptions& options) {
  LeverArmResult out;
  LeverArm(imu, lateral, options, &out);
  return out;
}

Rigid2d FitRigid2d(const std::vector<double>& px, const std::vector<double>& py,
                   const std::vector<double>& qx, const std::vector<double>& qy) {
  Rigid2d fit;
  double mpx = 0, mpy = 0, mqx = 0, mqy = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    if (!std::isfinite(px[i] + py[i] + qx[i] + qy[i])) continue;
    mpx += px[i];
    mpy += py[i];
    mqx += qx[i];
    mqy += qy[i];
    ++count;
  }
  if (count == 0) return fit;
  mpx /= count;
  mpy /= count;
  mqx /= count;
  mqy /= count;
  double dot = 0.0, cross = 0.0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    if (!std::isfinite(px[i] + py[i] + qx[i] + qy[i])) continue;
    const double ax = px[i] - mpx, ay = py[i] - mpy, bx = qx[i] - mqx, by = qy[i] - mqy;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
  }
  // min sum |R p_i + t - q_i|^2: phi = atan2(sum cross, sum dot), t = mean(q) - R mean(p).
  fit.rotation_rad = (dot == 0.0 && cross == 0.0) ? 0.0 : std::atan2(cross, dot);
  const double c = std::cos(fit.rotation_rad), s = std::sin(fit.rotation_rad);
  fit.tx = mqx - (c * mpx - s * mpy);
  fit.ty = mqy - (s * mpx + c * mpy);
  return fit;
}

namespace {

// The fixes of the first moving stretch: from the first GPS interval faster than moving_speed,
// for duration_s. Returns [begin, end) fix indices (empty when GPS never moves).
signal::Interval FirstMovingStretch(const GpsArrays& gps, const GpsVelocityResult& velocity,
                                    const DeadReckoningOptions& options) {
  signal::Interval stretch;
  double t_start = kNaN;
  for (std::size_t k = 0; k < velocity.t_s.size(); ++k) {
    if (velocity.speed_mps[k] > options.moving_speed_mps) {
      t_start = velocity.t_s[k] - 0.5 * velocity.dt_s[k];  // the fix before the interval
      break;
    }
  }
  if (!std::isfinite(t_start)) return stretch;
  std::size_t k = 0;
  while (k < gps.size() && gps.t_s[k] < t_start - 1e-9) ++k;
  stretch.begin = k;
  while (k < gps.size() && gps.t_s[k] <= t_start + options.alignment_duration_s) ++k;
  stretch.end = k;
  return stretch;
}

}  // namespace

void DeadReckoning(const std::vector<double>& t_s, const std::vector<double>& yaw_enu_rad,
                   const std::vector<double>& speed_mps, const GpsArrays* gps,
                   const GpsVelocityResult* gps_velocity, const DeadReckoningOptions& options,
                   DeadReckoningResult* out_ptr) {
  DeadReckoningResult& out = *out_ptr;
  out.alignment_start_s = out.alignment_end_s = kNaN;
  out.alignment_fixes = 0;
  out.aligned = false;
  const std::size_t n = t_s.size();
  out.ve_mps.resize(n);
  out.vn_mps.resize(n);
  out.east_m.resize(n);
  out.north_m.resize(n);
  double e = 0.0, nn = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    double sin_yaw = 0.0, cos_yaw = 0.0;
    SinCos(yaw_enu_rad[k], &sin_yaw, &cos_yaw);
    out.ve_mps[k] = cos_yaw * speed_mps[k];  // Ve = cos(yaw) v
    out.vn_mps[k] = sin_yaw * speed_mps[k];  // Vn = sin(yaw) v
    if (k > 0) {
      // Trapezoid, as signal::CumulativeTrapezoid (fused into this pass).
      const double dt = t_s[k] - t_s[k - 1];
      const double de = 0.5 * (out.ve_mps[k - 1] + out.ve_mps[k]) * dt;
      const double dn = 0.5 * (out.vn_mps[k - 1] + out.vn_mps[k]) * dt;
      if (std::isfinite(de)) e += de;
      if (std::isfinite(dn)) nn += dn;
    }
    out.east_m[k] = e;
    out.north_m[k] = nn;
  }

  Rigid2d fit;
  if (options.alignment == AlignmentMode::kFixedAngle) {
    fit.rotation_rad = options.fixed_rotation_deg * kDegToRad;
    out.aligned = true;
  } else if (options.alignment == AlignmentMode::kEstimated && gps != nullptr &&
             gps_velocity != nullptr) {
    const signal::Interval stretch = FirstMovingStretch(*gps, *gps_velocity, options);
    if (stretch.end >= stretch.begin + 2) {
      std::vector<double> t_fix(gps->t_s.begin() + stretch.begin, gps->t_s.begin() + stretch.end);
      const std::vector<double> px = signal::InterpolateAt(t_s, out.east_m, t_fix);
      const std::vector<double> py = signal::InterpolateAt(t_s, out.north_m, t_fix);
      const std::vector<double> qx(gps->east_m.begin() + stretch.begin,
                                   gps->east_m.begin() + stretch.end);
      const std::vector<double> qy(gps->north_m.begin() + stretch.begin,
                                   gps->north_m.begin() + stretch.end);
      fit = FitRigid2d(px, py, qx, qy);
      out.alignment_start_s = t_fix.front();
      out.alignment_end_s = t_fix.back();
      out.alignment_fixes = t_fix.size();
      out.aligned = true;
    }
  }
  if (options.alignment == AlignmentMode::kFixedAngle && gps != nullptr && gps->size() > 0) {
    // Offset: the rotated track passes through the GPS position at the first fix it covers.
    const double e0 = signal::InterpolateOne(t_s, out.east_m, gps->t_s.front());
    const double n0 = signal::InterpolateOne(t_s, out.north_m, gps->t_s.front());
    if (std::isfinite(e0) && std::isfinite(n0)) {
      const double c = std::cos(fit.rotation_rad), s = std::sin(fit.rotation_rad);
      fit.tx = gps->east_m.front() - (c * e0 - s * n0);
      fit.ty = gps->north_m.front() - (s * e0 + c * n0);
    }
  }
  out.rotation_rad = fit.rotation_rad;
  out.offset_east_m = fit.tx;
  out.offset_north_m = fit.ty;
  const double c = std::cos(fit.rotation_rad), s = std::sin(fit.rotation_rad);
  out.east_aligned_m.resize(n);
  out.north_aligned_m.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    out.east_aligned_m[k] = c * out.east_m[k] - s * out.north_m[k] + fit.tx;
    out.north_aligned_m[k] = s * out.east_m[k] + c * out.north_m[k] + fit.ty;
  }
}

DeadReckoningResult DeadReckoning(const std::vector<double>& t_s,
                                  const std::vector<double>& yaw_enu_rad,
                                  const std::vector<double>& speed_mps, const GpsArrays* gps,
                                  const GpsVelocityResult* gps_velocity,
                                  const DeadReckoningOptions& options) {
  DeadReckoningResult out;
  DeadReckoning(t_s, yaw_enu_rad, speed_mps, gps, gps_velocity, options, &out);
  return out;
}

}  // namespace nav::closed_form
