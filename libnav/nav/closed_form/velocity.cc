#include "nav/closed_form/velocity.h"

#include <algorithm>
#include <cmath>

#include "nav/core/frames.h"

namespace nav::closed_form {

GpsVelocityResult GpsVelocity(const GpsArrays& gps) {
  GpsVelocityResult out;
  const std::size_t n = gps.size() > 0 ? gps.size() - 1 : 0;
  out.t_s.reserve(n);
  out.speed_mps.reserve(n);
  out.course_enu_rad.reserve(n);
  out.dt_s.reserve(n);
  for (std::size_t k = 1; k < gps.size(); ++k) {
    const double dt = gps.t_s[k] - gps.t_s[k - 1];
    if (!(dt > 0.0)) continue;
    const double de = gps.east_m[k] - gps.east_m[k - 1];
    const double dn = gps.north_m[k] - gps.north_m[k - 1];
    out.t_s.push_back(0.5 * (gps.t_s[k] + gps.t_s[k - 1]));
    out.speed_mps.push_back(std::hypot(de, dn) / dt);  // |p_k - p_{k-1}| / dt
    out.course_enu_rad.push_back(std::atan2(dn, de));
    out.dt_s.push_back(dt);
  }
  return out;
}

void DetectStationary(const ImuArrays& imu, const GpsVelocityResult* gps_velocity,
                      const StationaryOptions& options, StationaryResult* out_ptr) {
  StationaryResult& out = *out_ptr;
  const std::size_t n = imu.size();
  const double dt = imu.median_dt_s > 0.0 ? imu.median_dt_s : signal::MedianInterval(imu.t_s);
  std::size_t half = 1;
  if (dt > 0.0) {
    half = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::lround(0.5 * options.window_s / dt)));
  }
  out.used_gps = options.use_gps && gps_velocity != nullptr && gps_velocity->t_s.size() >= 2;
  if (out.used_gps) {
    // Median of 3 first: one jittery or outlier fix must not break a stop into pieces.
    signal::InterpolateAt(gps_velocity->t_s, signal::MedianOf3(gps_velocity->speed_mps), imu.t_s,
                          &out.gps_speed_mps);
  } else {
    out.gps_speed_mps.assign(n, kNaN);
  }
  // One pass: both moving standard deviations (signal::MovingStdDev's running sums, in lockstep)
  // and the per-sample decision.
  out.accel_std_mps2.resize(n);
  out.gyro_std_radps.resize(n);
  out.stationary.resize(n);
  signal::RunningMoments accel(imu.accel_x_mps2.data(), n), gyro(imu.gyro_norm_radps.data(), n);
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < n; ++k) {
    signal::SlideCentredWindow(
        k, n, half, &lo, &hi,
        [&](std::size_t i) {
          accel.Add(i);
          gyro.Add(i);
        },
        [&](std::size_t i) {
          accel.Remove(i);
          gyro.Remove(i);
        });
    const double accel_std = accel.StdDev(), gyro_std = gyro.StdDev();
    out.accel_std_mps2[k] = accel_std;
    out.gyro_std_radps[k] = gyro_std;
    const bool quiet =
        accel_std < options.accel_std_threshold_mps2 && gyro_std < options.gyro_std_threshold_radps;
    const double v = out.gps_speed_mps[k];
    const bool gps_agrees = !std::isfinite(v) || v < options.gps_speed_threshold_mps;
    out.stationary[k] = quiet && gps_agrees;
  }
  out.windows = signal::RunsLongerThan(imu.t_s, out.stationary, options.min_duration_s);
}

StationaryResult DetectStationary(const ImuArrays& imu, const GpsVelocityResult* gps_velocity,
                                  const StationaryOptions& options) {
  StationaryResult out;
  DetectStationary(imu, gps_velocity, options, &out);
  return out;
}

namespace {

double MeanPitch(const ImuArrays& imu, const StationaryResult& stationary, PitchSource source,
                 bool* from_onboard) {
  *from_onboard = false;
  if (source == PitchSource::kNone) return 0.0;
  const double onboard = signal::Mean(imu.onboard_pitch_rad);
  if ((source == PitchSource::kAuto || source == PitchSource::kOnboard) && std::isfinite(onboard)) {
    *from_onboard = true;
    return onboard;
  }
  // At rest the specific force is gravity's reaction: f = g (sin p, ., .) with nose-up p > 0, so
  // p = atan2(f_x, sqrt(f_y^2 + f_z^2)). Averaged over the stationary windows, else all samples.
  double sum = 0.0;
  std::size_t count = 0;
  auto add = [&](std::size_t k) {
    const double p =
        std::atan2(imu.accel_x_mps2[k], std::hypot(imu.accel_y_mps2[k], imu.accel_z_mps2[k]));
    if (std::isfinite(p)) {
      sum += p;
      ++count;
    }
  };
  for (const signal::Interval& w : stationary.windows) {
    for (std::size_t k = w.begin; k < w.end; ++k) add(k);
  }
  if (count == 0) {
    for (std::size_t k = 0; k < imu.size(); ++k) add(k);
  }
  return count ? sum / static_cast<double>(count) : 0.0;
}

double AccelOffset(const std::vector<double>& aligned, const StationaryResult& stationary,
                   OffsetSource source) {
  if (source == OffsetSource::kNone) return 0.0;
  if (source == OffsetSource::kStationaryMean && !stationary.windows.empty()) {
    double sum = 0.0;
    std::size_t count = 0;
    for (const signal::Interval& w : stationary.windows) {
      for (std::size_t k = w.begin; k < w.end; ++k) {
        if (!std::isfinite(aligned[k])) continue;
        sum += aligned[k];
        ++count;
      }
    }
    if (count) return sum / static_cast<double>(count);
  }
  const double mean = signal::Mean(aligned);
  return std::isfinite(mean) ? mean : 0.0;
}

}  // namespace

void ForwardVelocity(const ImuArrays& imu, const StationaryResult& stationary,
                     const ForwardVelocityOptions& options, ForwardVelocityResult* out_ptr) {
  ForwardVelocityResult& out = *out_ptr;
  out.window_accel_bias_mps2.clear();
  out.window_speed_offset_mps.clear();
  out.pitch_from_onboard = false;
  const std::size_t n = imu.size();
  out.mean_pitch_rad = MeanPitch(imu, stationary, options.pitch_source, &out.pitch_from_onboard);
  const double cos_pitch = std::cos(out.mean_pitch_rad);
  out.accel_aligned_mps2.resize(n);
  out.speed_raw_mps.resize(n);
  // One pass: a_x cos(mean pitch) and its trapezoid integral (signal::CumulativeTrapezoid from 0).
  double v_raw = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = imu.accel_x_mps2[k] * cos_pitch;
    out.accel_aligned_mps2[k] = a;
    if (k > 0) {
      const double increment =
          signal::TrapezoidIncrement(out.accel_aligned_mps2[k - 1], a, imu.t_s[k] - imu.t_s[k - 1]);
      if (std::isfinite(increment)) v_raw += increment;
    }
    out.speed_raw_mps[k] = v_raw;
  }
  out.accel_offset_mps2 = AccelOffset(out.accel_aligned_mps2, stationary, options.offset_source);

  out.accel_corrected_mps2.resize(n);
  out.speed_offset_mps.resize(n);
  out.speed_mps.resize(n);
  const auto& windows = stationary.windows;
  std::size_t w = 0;
  double bias = 0.0;          // accumulated window accel bias [m/s^2]
  double speed_offset = 0.0;  // accumulated window speed offset [m/s]
  double v_offset_only = 0.0, v_integrated = 0.0;
  auto offset_removed = [&](std::size_t k) {
    const double a = out.accel_aligned_mps2[k] - out.accel_offset_mps2;
    return std::isfinite(a) ? a : 0.0;
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (w < windows.size() && k == windows[w].begin && options.remove_window_accel_bias) {
      // Bias since the last window: mean of the still-uncorrected acceleration over this window.
      double sum = 0.0;
      for (std::size_t j = windows[w].begin; j < windows[w].end; ++j)
        sum += offset_removed(j) - bias;
      bias += sum / static_cast<double>(windows[w].end - windows[w].begin);
      out.window_accel_bias_mps2.push_back(bias);
    }
    double a = offset_removed(k) - bias;
    if (std::fabs(a) < options.vibration_threshold_mps2) a = 0.0;  // vibration threshold
    out.accel_corrected_mps2[k] = a;
    if (k > 0) {
      const double dt = imu.t_s[k] - imu.t_s[k - 1];
      v_offset_only += signal::TrapezoidIncrement(offset_removed(k - 1), offset_removed(k), dt);
      v_integrated += signal::TrapezoidIncrement(out.accel_corrected_mps2[k - 1], a, dt);
    }
    out.speed_offset_mps[k] = v_offset_only;
    out.speed_mps[k] = v_integrated - speed_offset;
    // Negative speed is clamped to 0 once a sample is final: at once outside the windows, at the
    // window's end (after its drift is removed) inside one.
    if (w < windows.size() && k + 1 == windows[w].end) {
      if (options.remove_window_velocity) {
        // The car is at rest: the mean speed over the window is drift; remove it from here on.
        double sum = 0.0;
        for (std::size_t j = windows[w].begin; j < windows[w].end; ++j) sum += out.speed_mps[j];
        const double drift = sum / static_cast<double>(windows[w].end - windows[w].begin);
        speed_offset += drift;
        for (std::size_t j = windows[w].begin; j < windows[w].end; ++j) out.speed_mps[j] -= drift;
        out.window_speed_offset_mps.push_back(drift);
      }
      if (options.clamp_negative) {
        for (std::size_t j = windows[w].begin; j < windows[w].end; ++j) {
          out.speed_mps[j] = std::max(0.0, out.speed_mps[j]);
        }
      }
      ++w;
    } else if (options.clamp_negative && !(w < windows.size() && k >= windows[w].begin)) {
      out.speed_mps[k] = std::max(0.0, out.speed_mps[k]);
    }
  }
}

ForwardVelocityResult ForwardVelocity(const ImuArrays& imu, const StationaryResult& stationary,
                                      const ForwardVelocityOptions& options) {
  ForwardVelocityResult out;
  ForwardVelocity(imu, stationary, options, &out);
  return out;
}

}  // namespace nav::closed_form
