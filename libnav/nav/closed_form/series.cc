#include "nav/closed_form/series.h"

#include <cmath>

#include "nav/signal/signal.h"

namespace nav::closed_form {

bool ImuArrays::HasMag() const {
  for (std::size_t k = 0; k < size(); ++k) {
    if (std::isfinite(mag_x_tesla[k]) && std::isfinite(mag_y_tesla[k])) return true;
  }
  return false;
}

bool ImuArrays::HasOnboard() const {
  for (double yaw : onboard_yaw_enu_rad) {
    if (std::isfinite(yaw)) return true;
  }
  return false;
}

void ExtractImu(const ImuSeries& imu, TimeNs t0_ns, ImuArrays* out_ptr) {
  ImuArrays& out = *out_ptr;
  const std::size_t n = imu.size();
  std::vector<double>* const columns[] = {
      &out.t_s,          &out.accel_x_mps2, &out.accel_y_mps2,        &out.accel_z_mps2,
      &out.gyro_x_radps, &out.gyro_y_radps, &out.gyro_z_radps,        &out.gyro_norm_radps,
      &out.mag_x_tesla,  &out.mag_y_tesla,  &out.onboard_yaw_enu_rad, &out.onboard_pitch_rad};
  for (std::vector<double>* column : columns) column->resize(n);
  out.interval_scratch_s.resize(n > 0 ? n - 1 : 0);
  // Raw pointers: stores through them cannot alias the vectors' own pointers, so the loop keeps
  // them in registers.
  double* const t = out.t_s.data();
  double* const ax = out.accel_x_mps2.data();
  double* const ay = out.accel_y_mps2.data();
  double* const az = out.accel_z_mps2.data();
  double* const gx = out.gyro_x_radps.data();
  double* const gy = out.gyro_y_radps.data();
  double* const gz = out.gyro_z_radps.data();
  double* const gn = out.gyro_norm_radps.data();
  double* const mx = out.mag_x_tesla.data();
  double* const my = out.mag_y_tesla.data();
  double* const yaw = out.onboard_yaw_enu_rad.data();
  double* const pitch = out.onboard_pitch_rad.data();
  double* const dt = out.interval_scratch_s.data();
  std::size_t k = 0;
  TimeNs last_ns = 0;
  for (const ImuSample& s : imu.samples) {
    if (k > 0 && s.time_ns <= last_ns) continue;  // non-increasing time: dropped
    last_ns = s.time_ns;
    t[k] = NanosToSeconds(s.time_ns - t0_ns);
    ax[k] = s.accel_mps2.x();
    ay[k] = s.accel_mps2.y();
    az[k] = s.accel_mps2.z();
    gx[k] = s.gyro_radps.x();
    gy[k] = s.gyro_radps.y();
    gz[k] = s.gyro_radps.z();
    gn[k] = s.gyro_radps.norm();
    mx[k] = s.mag_tesla.x();
    my[k] = s.mag_tesla.y();
    yaw[k] = s.onboard.yaw_enu_rad;
    pitch[k] = s.onboard.pitch_rad;
    if (k > 0) dt[k - 1] = t[k] - t[k - 1];  // the intervals of the median, in the same pass
    ++k;
  }
  for (std::vector<double>* column : columns) column->resize(k);
  out.interval_scratch_s.resize(k > 0 ? k - 1 : 0);
  out.median_dt_s = signal::MedianOfIntervalsInPlace(&out.interval_scratch_s);
}

ImuArrays ExtractImu(const ImuSeries& imu, TimeNs t0_ns) {
  ImuArrays out;
  ExtractImu(imu, t0_ns, &out);
  return out;
}

void ExtractGps(const GpsSeries& gps, TimeNs t0_ns, GpsArrays* out_ptr) {
  GpsArrays& out = *out_ptr;
  out.t_s.clear();
  out.east_m.clear();
  out.north_m.clear();
  out.skipped_non_finite = out.skipped_zone_change = out.skipped_non_increasing = 0;
  out.t_s.reserve(gps.size());
  out.east_m.reserve(gps.size());
  out.north_m.reserve(gps.size());
  bool have_origin = false;
  TimeNs last_ns = 0;
  for (const GpsFix& fix : gps.fixes) {
    if (!std::isfinite(fix.utm_easting_m) || !std::isfinite(fix.utm_northing_m)) {
      ++out.skipped_non_finite;
      continue;
    }
    if (!have_origin) {
      have_origin = true;
      out.origin_easting_m = fix.utm_easting_m;
      out.origin_northing_m = fix.utm_northing_m;
      out.utm_zone = fix.utm_zone;
    } else if (fix.utm_zone != out.utm_zone) {
      ++out.skipped_zone_change;
      continue;
    } else if (fix.time_ns <= last_ns) {
      ++out.skipped_non_increasing;
      continue;
    }
    last_ns = fix.time_ns;
    out.t_s.push_back(NanosToSeconds(fix.time_ns - t0_ns));
    out.east_m.push_back(fix.utm_easting_m - out.origin_easting_m);
    out.north_m.push_back(fix.utm_northing_m - out.origin_northing_m);
  }
}

GpsArrays ExtractGps(const GpsSeries& gps, TimeNs t0_ns) {
  GpsArrays out;
  ExtractGps(gps, t0_ns, &out);
  return out;
}

}  // namespace nav::closed_form
