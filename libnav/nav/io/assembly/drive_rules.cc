// The individual real-log rules of nav/io/assembly/drive_assembler.h.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/core/units.h"
#include "nav/io/assembly/clock_choice.h"
#include "nav/io/assembly/drive_assembler.h"

namespace nav {
namespace {

std::string Format(const char* format, double a, double b = 0.0) {
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), format, a, b);
  return buffer;
}

// True when `value` is within a factor of `tolerance` of `target`.
bool NearRatio(double value, double target, double tolerance = 1.3) {
  return value > target / tolerance && value < target * tolerance;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const std::size_t k = std::min(
      values.size() - 1, static_cast<std::size_t>(fraction * static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

double StdDev(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values) sum += (v - mean) * (v - mean);
  return std::sqrt(sum / static_cast<double>(values.size() - 1));
}

Eigen::Vector4d QuaternionFromRollPitchYaw(double roll, double pitch, double yaw) {
  // q = qz(yaw) * qy(pitch) * qx(roll), as tf's quaternion_from_euler(roll, pitch, yaw).
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2);
  const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}

}  // namespace

UnitDecision MagUnitFromMagnitude(double median_norm) {
  UnitDecision decision;
  const std::string measured = Format("median |B| = %.6g in the log's unit", median_norm);
  if (median_norm >= 5e-6 && median_norm <= 3e-4) {
    decision = {"tesla", 1.0, measured + ": tesla (Earth's field is 25-65 uT)", ""};
  } else if (median_norm >= 0.05 && median_norm <= 3.0) {
    decision = {"gauss", kGaussToTesla,
                measured + ": gauss (Earth's field is 0.25-0.65 G); converted to tesla (x 1e-4)",
                "mag-unit-gauss"};
  } else if (median_norm >= 5.0 && median_norm <= 300.0) {
    decision = {"microtesla", kMicroteslaToTesla,
                measured + ": microtesla (Earth's field is 25-65 uT); converted to tesla (x 1e-6)",
                "mag-unit-microtesla"};
  } else {
    decision = {"unknown", 1.0,
                measured +
                    ": fits no unit (tesla 5e-6..3e-4, gauss 0.05..3, uT 5..300); kept as "
                    "tesla, use --mag-unit to say which",
                "mag-unit-unknown"};
  }
  return decision;
}

UnitDecision MagUnitFromSentenceRatio(double median_ratio) {
  const std::string measured = Format("decoded field / $VNYMR field (gauss) = %.4g", median_ratio);
  if (NearRatio(median_ratio, 1.0)) {
    return {"gauss", kGaussToTesla,
            measured +
                ": the decoded field is in gauss (sensor_msgs/MagneticField specifies tesla); "
                "converted to tesla (x 1e-4)",
            "mag-unit-gauss"};
  }
  if (NearRatio(median_ratio, 1e-4)) return {"tesla", 1.0, measured + ": tesla", ""};
  if (NearRatio(median_ratio, 100.0)) {
    return {"microtesla", kMicroteslaToTesla,
            measured + ": microtesla; converted to tesla (x 1e-6)", "mag-unit-microtesla"};
  }
  return {"", 1.0, measured + ": fits no unit", ""};
}

UnitDecision GyroUnitFromSentenceRatio(double median_ratio) {
  const std::string measured = Format("decoded rate / $VNYMR rate (rad/s) = %.4g", median_ratio);
  if (NearRatio(median_ratio, 1.0, 1.1)) return {"rad/s", 1.0, measured, ""};
  if (NearRatio(median_ratio, kDegToRad, 1.1)) {
    return {"rad/s-twice", kRadToDeg,
            measured +
                ": the driver converted rad/s to rad/s again (pi/180 too small); "
                "multiplied by 180/pi",
            "gyro-rad-twice"};
  }
  if (NearRatio(median_ratio, kRadToDeg, 1.1)) {
    return {"deg/s", kDegToRad, measured + ": deg/s; converted to rad/s", "gyro-deg-per-s"};
  }
  return {"", 1.0, measured + ": fits no unit", ""};
}

UnitDecision GyroUnitFromHeadingRate(const std::vector<double>& gyro_down,
                                     const std::vector<double>& heading_rad,
                                     const std::vector<TimeNs>& times) {
  double gh = 0.0, hh = 0.0;
  std::size_t used = 0;
  for (std::size_t i = 1; i < gyro_down.size() && i < heading_rad.size() && i < times.size(); ++i) {
    const double dt = NanosToSeconds(times[i] - times[i - 1]);
    if (!(dt > 0.0 && dt < 2.0) || !std::isfinite(gyro_down[i]) || !std::isfinite(heading_rad[i]) ||
        !std::isfinite(heading_rad[i - 1])) {
      continue;
    }
    // h' = wrap(heading_i - heading_{i-1}) / dt [rad/s, clockwise = down-axis positive].
    const double rate = WrapAngle(heading_rad[i] - heading_rad[i - 1]) / dt;
    gh += gyro_down[i] * rate;
    hh += rate * rate;
    ++used;
  }
  if (used < 10 || std::sqrt(hh / static_cast<double>(used)) < 0.05) {
    return {"", 1.0, "too little turning to compare with the onboard heading rate", ""};
  }
  // |k|: an ENU yaw (counter-clockwise) gives k = -1 where a compass heading gives +1.
  const double k = std::abs(gh / hh);
  const std::string measured = Format("gyro z / onboard heading rate = %.4g", k);
  if (NearRatio(k, 1.0, 1.5)) return {"rad/s", 1.0, measured, ""};
  if (NearRatio(k, kDegToRad, 1.5)) {
    return {"rad/s-twice", kRadToDeg, measured + ": rad/s converted twice; multiplied by 180/pi",
            "gyro-rad-twice"};
  }
  if (NearRatio(k, kRadToDeg, 1.5)) {
    return {"deg/s", kDegToRad, measured + ": deg/s; converted to rad/s", "gyro-deg-per-s"};
  }
  return {"", 1.0, measured + ": disagrees with the onboard heading in no known way", ""};
}

UnitDecision GyroUnitFromMagnitude(const std::vector<double>& gyro_norms,
                                   const std::vector<double>& horizontal_accel) {
  const double p999 = Percentile(gyro_norms, 0.999);
  const double p99 = Percentile(gyro_norms, 0.99);
  if (p999 > 8.0) {
    return {"deg/s", kDegToRad,
            Format("99.9th percentile |gyro| = %.3g: no car turns at 8 rad/s, so the gyro is in "
                   "deg/s; converted to rad/s (use --gyro-unit rad/s if this is wrong)",
                   p999),
            "gyro-deg-per-s"};
  }
  const double accel_std = StdDev(horizontal_accel);
  if (!gyro_norms.empty() && p99 < 0.02 && accel_std > 0.5) {
    return {"rad/s", 1.0,
            Format("99th percentile |gyro| = %.3g rad/s while the horizontal accelerometer varies "
                   "by %.2g m/s^2: the gyro looks pi/180 too small (rad/s converted twice?); "
                   "kept as is, use --gyro-unit rad/s-twice to correct it",
                   p99, accel_std),
            "gyro-rad-twice-suspected"};
  }
  return {"rad/s", 1.0, Format("99.9th percentile |gyro| = %.3g rad/s: plausible", p999), ""};
}

UnitDecision GyroUnitFromTurning(const ImuSeries& imu, const GpsSeries& gps) {
  double num = 0.0, den = 0.0;
  std::size_t used = 0;
  std::size_t k = 0;  // first IMU sample of the interval
  for (std::size_t i = 1; i < gps.fixes.size(); ++i) {
    const GpsFix& a = gps.fixes[i - 1];
    const GpsFix& b = gps.fixes[i];
    const double dt = NanosToSeconds(b.time_ns - a.time_ns);
    if (!(dt > 0.0 && dt < 3.0)) continue;
    // v = |delta UTM| / dt [m/s] (same zone assumed over one interval).
    const double v =
        std::hypot(b.utm_easting_m - a.utm_easting_m, b.utm_northing_m - a.utm_northing_m) / dt;
    while (k < imu.size() && imu.samples[k].time_ns < a.time_ns) ++k;
    double sum_ay = 0.0, sum_wz = 0.0;
    std::size_t n = 0;
    for (std::size_t j = k; j < imu.size() && imu.samples[j].time_ns < b.time_ns; ++j) {
      sum_ay += imu.samples[j].accel_mps2.y();
      sum_wz += imu.samples[j].gyro_radps.z();
      ++n;
    }
    if (n == 0 || v < 3.0) continue;
    const double centripetal = v * sum_wz / static_cast<double>(n);  // v * omega [m/s^2]
    const double lateral = sum_ay / static_cast<double>(n);
    if (std::abs(lateral) < 0.3 && std::abs(centripetal) < 0.3) continue;
    num += lateral * centripetal;
    den += centripetal * centripetal;
    ++used;
  }
  if (used < 10 || den <= 0.0) {
    return {"", 1.0, "too few turns at speed to compare the gyro with the lateral acceleration",
            ""};
  }
  const double slope = num / den;
  const std::string measured = Format("lateral accel / (GPS speed x gyro z) = %.4g", slope);
  if (NearRatio(slope, 1.0, 1.5)) return {"rad/s", 1.0, measured, ""};
  if (NearRatio(slope, kRadToDeg, 1.5)) {
    return {"rad/s", 1.0,
            measured +
                ": the gyro looks pi/180 too small (rad/s converted twice?); kept as is, "
                "use --gyro-unit rad/s-twice to correct it",
            "gyro-scale-suspected"};
  }
  if (NearRatio(slope, kDegToRad, 1.5)) {
    return {"rad/s", 1.0,
            measured +
                ": the gyro looks 180/pi too large (deg/s?); kept as is, use --gyro-unit "
                "deg/s to correct it",
            "gyro-scale-suspected"};
  }
  return {"", 1.0, measured + ": fits no unit", ""};
}

namespace {

// GPS speed at fix i from the fixes two before and two after, when they are 1-3 s apart each
// (v = |p(i+2) - p(i-2)| / (t(i+2) - t(i-2)) [m/s]); NaN otherwise.
double CentredGpsSpeed(const GpsSeries& gps, std::size_t i) {
  if (i < 2 || i + 2 >= gps.fixes.size()) return kNaN;
  for (std::size_t k = i - 1; k <= i + 2; ++k) {
    const double dt = NanosToSeconds(gps.fixes[k].time_ns - gps.fixes[k - 1].time_ns);
    if (!(dt > 0.0 && dt < 3.0)) return kNaN;
  }
  const GpsFix& a = gps.fixes[i - 2];
  const GpsFix& b = gps.fixes[i + 2];
  return std::hypot(b.utm_easting_m - a.utm_easting_m, b.utm_northing_m - a.utm_northing_m) /
         NanosToSeconds(b.time_ns - a.time_ns);
}

// Running integral of accel x over the IMU samples, I(t_k) = sum_{j<k} a_x(j) (t_{j+1} - t_j)
// [m/s], with steps longer than 2 s (gaps) counted as zero.
std::vector<double> AccelXIntegral(const ImuSeries& imu) {
  std::vector<double> integral(imu.size(), 0.0);
  for (std::size_t k = 1; k < imu.size(); ++k) {
    const double dt = NanosToSeconds(imu.samples[k].time_ns - imu.samples[k - 1].time_ns);
    integral[k] = integral[k - 1] + (dt < 2.0 ? imu.samples[k - 1].accel_mps2.x() * dt : 0.0);
  }
  return integral;
}

// The running integral at time t, linearly interpolated; NaN outside the IMU's span.
double IntegralAt(const ImuSeries& imu, const std::vector<double>& integral, TimeNs t) {
  if (imu.empty() || t < imu.samples.front().time_ns || t > imu.samples.back().time_ns) return kNaN;
  const auto it = std::lower_bound(imu.samples.begin(), imu.samples.end(), t,
                                   [](const ImuSample& s, TimeNs v) { return s.time_ns < v; });
  const std::size_t k = static_cast<std::size_t>(it - imu.samples.begin());
  if (k == 0 || imu.samples[k].time_ns == t) return integral[k];
  const double span = NanosToSeconds(imu.samples[k].time_ns - imu.samples[k - 1].time_ns);
  const double w = NanosToSeconds(t - imu.samples[k - 1].time_ns) / span;
  return integral[k - 1] + w * (integral[k] - integral[k - 1]);
}

}  // namespace

UnitDecision MountingFromSpeedChanges(const ImuSeries& imu, const GpsSeries& gps) {
  const std::vector<double> integral = AccelXIntegral(imu);
  std::vector<double> dv_gps, dv_imu;
  std::size_t moving = 0;
  for (std::size_t i = 0; i < gps.fixes.size(); ++i) {
    // The first later fix 4-8 s after fix i.
    std::size_t j = i + 1;
    while (j < gps.fixes.size() &&
           NanosToSeconds(gps.fixes[j].time_ns - gps.fixes[i].time_ns) < 4.0) {
      ++j;
    }
    if (j >= gps.fixes.size() ||
        NanosToSeconds(gps.fixes[j].time_ns - gps.fixes[i].time_ns) > 8.0) {
      continue;
    }
    const double dv = CentredGpsSpeed(gps, j) - CentredGpsSpeed(gps, i);
    const double di = IntegralAt(imu, integral, gps.fixes[j].time_ns) -
                      IntegralAt(imu, integral, gps.fixes[i].time_ns);
    if (!std::isfinite(dv) || !std::isfinite(di)) continue;
    dv_gps.push_back(dv);
    dv_imu.push_back(di);
    moving += std::abs(dv) > 1.0;
  }
  if (moving < 10) return {"", 1.0, "too few speed changes to check the sensor's x direction", ""};
  const double n = static_cast<double>(dv_gps.size());
  double mean_g = 0.0, mean_i = 0.0;
  for (std::size_t k = 0; k < dv_gps.size(); ++k) {
    mean_g += dv_gps[k] / n;
    mean_i += dv_imu[k] / n;
  }
  double cov = 0.0, var_g = 0.0, var_i = 0.0;
  for (std::size_t k = 0; k < dv_gps.size(); ++k) {
    cov += (dv_imu[k] - mean_i) * (dv_gps[k] - mean_g);
    var_g += (dv_gps[k] - mean_g) * (dv_gps[k] - mean_g);
    var_i += (dv_imu[k] - mean_i) * (dv_imu[k] - mean_i);
  }
  if (!(var_g > 0.0 && var_i > 0.0)) return {"", 1.0, "no speed changes", ""};
  const double slope = cov / var_g, correlation = cov / std::sqrt(var_g * var_i);
  const std::string measured =
      Format("integrated accel x / GPS speed change = %.3g (correlation %.2f)", slope, correlation);
  if (correlation > 0.7 && slope > 0.5 && slope < 2.0) return {"forward", 1.0, measured, ""};
  if (correlation < -0.7 && slope < -0.5 && slope > -2.0) {
    return {"reversed", 1.0,
            measured +
                ": the accelerometer's x axis points the other way than the mounting assumes "
                "(the IMU looks mounted with x pointing backward: use --mounting backward, or "
                "--mounting forward if it is already given)",
            "mounting-backward-suspected"};
  }
  return {"", 1.0, measured + ": unclear", ""};
}

OnboardAttitude OnboardFromVn100(SensorMounting mounting, double heading_deg, double pitch_deg,
                                 double roll_deg) {
  OnboardAttitude attitude;
  double heading = heading_deg * kDegToRad;
  double pitch = pitch_deg * kDegToRad;
  double roll = roll_deg * kDegToRad;
  if (mounting == SensorMounting::kBackwardFrd) {
    heading += kPi;  // the sensor's x points to the rear
    pitch = -pitch;
    roll = -roll;
  }
  attitude.yaw_enu_rad = CompassHeadingToYawEnu(heading);
  attitude.pitch_rad = pitch;
  attitude.roll_rad = roll;
  return attitude;
}

Eigen::Vector3d QuaternionToYawPitchRoll(const Eigen::Vector4d& q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  return {yaw, pitch, roll};
}

bool QuaternionFromDegreesAsRadians(const Eigen::Vector4d& xyzw, double yaw_deg, double pitch_deg,
                                    double roll_deg) {
  if (!xyzw.allFinite()) return false;
  const Eigen::Vector4d swapped = QuaternionFromRollPitchYaw(yaw_deg, pitch_deg, roll_deg);
  const Eigen::Vector4d ordered = QuaternionFromRollPitchYaw(roll_deg, pitch_deg, yaw_deg);
  const double n = xyzw.norm();
  if (n < 0.5) return false;
  return std::abs(std::abs(swapped.dot(xyzw)) / n - 1.0) < 1e-4 ||
         std::abs(std::abs(ordered.dot(xyzw)) / n - 1.0) < 1e-4;
}

TimelineFilter FilterTimeline(const std::vector<TimeNs>& times) {
  TimelineFilter filter;
  TimeNs last = 0;
  bool have_last = false;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const TimeNs t = times[i];
    if (t == kNoTime) {
      filter.skipped.Add("missing time stamp");
      continue;
    }
    if (have_last && t == last) {
      filter.skipped.Add("duplicate time stamp");
      continue;
    }
    if (have_last && t < last) {
      filter.skipped.Add("time going backwards");
      continue;
    }
    // A single sample ahead of both neighbours, whose neighbours are in order: skipping it keeps
    // the rest of the log (otherwise everything after it would look like going backwards).
    if (have_last && i + 1 < times.size() && times[i + 1] != kNoTime && times[i + 1] > last &&
        times[i + 1] < t) {
      filter.skipped.Add("time spike");
      continue;
    }
    filter.kept.push_back(i);
    last = t;
    have_last = true;
  }
  return filter;
}

std::vector<Gap> FindGaps(const std::vector<TimeNs>& times, double gap_factor) {
  std::vector<Gap> gaps;
  if (times.size() < 3) return gaps;
  std::vector<TimeNs> intervals;
  for (std::size_t i = 1; i < times.size(); ++i) intervals.push_back(times[i] - times[i - 1]);
  std::vector<TimeNs> sorted = intervals;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = static_cast<double>(sorted[sorted.size() / 2]);
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    if (static_cast<double>(intervals[i]) > gap_factor * median) {
      gaps.push_back({times[i], times[i + 1]});
    }
  }
  return gaps;
}

std::vector<RecordingSegment> SplitSegments(std::vector<TimeNs> times, double segment_gap_s) {
  std::vector<RecordingSegment> segments;
  if (times.empty()) return segments;
  std::sort(times.begin(), times.end());
  const TimeNs threshold = SecondsToNanos(segment_gap_s);
  RecordingSegment current{times.front(), times.front()};
  for (std::size_t i = 1; i < times.size(); ++i) {
    if (times[i] - times[i - 1] > threshold) {
      segments.push_back(current);
      current.start_ns = times[i];
    }
    current.end_ns = times[i];
  }
  segments.push_back(current);
  return segments;
}

double MedianRateHz(const std::vector<TimeNs>& times) {
  if (times.size() < 2) return 0.0;
  std::vector<TimeNs> intervals;
  for (std::size_t i = 1; i < times.size(); ++i) intervals.push_back(times[i] - times[i - 1]);
  std::nth_element(intervals.begin(), intervals.begin() + intervals.size() / 2, intervals.end());
  const double median_s = NanosToSeconds(intervals[intervals.size() / 2]);
  return median_s > 0.0 ? 1.0 / median_s : 0.0;
}

}  // namespace nav
