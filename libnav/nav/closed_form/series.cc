#include "nav/closed_form/series.h"

#include <cmath>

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

ImuArrays ExtractImu(const ImuSeries& imu, TimeNs t0_ns) {
  ImuArrays out;
  const std::size_t n = imu.size();
  for (auto* v : {&out.t_s, &out.accel_x_mps2, &out.accel_y_mps2, &out.accel_z_mps2,
                  &out.gyro_z_radps, &out.gyro_norm_radps, &out.mag_x_tesla, &out.mag_y_tesla,
                  &out.onboard_yaw_enu_rad, &out.onboard_pitch_rad}) {
    v->reserve(n);
  }
  TimeNs last_ns = 0;
  bool first = true;
  for (const ImuSample& s : imu.samples) {
    if (!first && s.time_ns <= last_ns) continue;
    first = false;
    last_ns = s.time_ns;
    out.t_s.push_back(NanosToSeconds(s.time_ns - t0_ns));
    out.accel_x_mps2.push_back(s.accel_mps2.x());
    out.accel_y_mps2.push_back(s.accel_mps2.y());
    out.accel_z_mps2.push_back(s.accel_mps2.z());
    out.gyro_z_radps.push_back(s.gyro_radps.z());
    out.gyro_norm_radps.push_back(s.gyro_radps.norm());
    out.mag_x_tesla.push_back(s.mag_tesla.x());
    out.mag_y_tesla.push_back(s.mag_tesla.y());
    out.onboard_yaw_enu_rad.push_back(s.onboard.yaw_enu_rad);
    out.onboard_pitch_rad.push_back(s.onboard.pitch_rad);
  }
  return out;
}

GpsArrays ExtractGps(const GpsSeries& gps, TimeNs t0_ns) {
  GpsArrays out;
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
  return out;
}

}  // namespace nav::closed_form
