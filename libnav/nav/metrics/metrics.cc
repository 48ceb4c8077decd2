#include "nav/metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/units.h"
#include "nav/signal/signal.h"

namespace nav::metrics {

namespace {

// Circular mean of angles [rad]: atan2(mean sin, mean cos).
double CircularMean(const std::vector<double>& angles_rad) {
  double s = 0.0, c = 0.0;
  for (double a : angles_rad) {
    if (!std::isfinite(a)) continue;
    s += std::sin(a);
    c += std::cos(a);
  }
  return (s == 0.0 && c == 0.0) ? kNaN : std::atan2(s, c);
}

// Removes the circular-mean offset from wrapped errors; returns the residuals in degrees.
std::vector<double> RemoveOffsetDeg(const std::vector<double>& errors_rad, double* offset_rad) {
  *offset_rad = CircularMean(errors_rad);
  std::vector<double> residual_deg;
  residual_deg.reserve(errors_rad.size());
  for (double e : errors_rad) residual_deg.push_back(WrapAngle(e - *offset_rad) * kRadToDeg);
  return residual_deg;
}

std::vector<double> Abs(std::vector<double> values) {
  for (double& v : values) v = std::fabs(v);
  return values;
}

}  // namespace

std::vector<bool> PlausibleGpsIntervals(const std::vector<double>& t_s,
                                        const std::vector<double>& speed_mps,
                                        double max_speed_change_mps2) {
  const std::size_t n = t_s.size();
  std::vector<bool> ok(n, true);
  if (!(max_speed_change_mps2 > 0.0)) return ok;
  for (std::size_t k = 1; k < n; ++k) {
    const double dt = t_s[k] - t_s[k - 1];
    if (!(dt > 0.0)) continue;
    if (std::fabs(speed_mps[k] - speed_mps[k - 1]) / dt > max_speed_change_mps2) {
      ok[k] = false;
      ok[k - 1] = false;
    }
  }
  return ok;
}

HeadingMetrics HeadingAgainstCourse(const std::vector<double>& t_s,
                                    const std::vector<double>& yaw_rad,
                                    const std::vector<double>& course_t_s,
                                    const std::vector<double>& course_rad,
                                    const std::vector<double>& course_speed_mps,
                                    const HeadingOptions& options) {
  HeadingMetrics out;
  const std::vector<double> yaw_unwrapped = signal::Unwrap(yaw_rad);
  const std::vector<double> yaw_at = signal::InterpolateAt(t_s, yaw_unwrapped, course_t_s);
  std::vector<double> errors;
  errors.reserve(course_t_s.size());
  const std::vector<bool> plausible =
      PlausibleGpsIntervals(course_t_s, course_speed_mps, options.max_speed_change_mps2);
  for (std::size_t i = 0; i < course_t_s.size(); ++i) {
    if (!(course_speed_mps[i] > options.min_speed_mps) || !std::isfinite(yaw_at[i])) continue;
    if (!plausible[i]) {
      ++out.outliers;
      continue;
    }
    errors.push_back(WrapAngle(yaw_at[i] - course_rad[i]));  // e = wrap(yaw - course)
  }
  out.count = errors.size();
  if (errors.empty()) return out;
  double offset = 0.0;
  out.residual_deg = RemoveOffsetDeg(errors, &offset);
  out.offset_deg = offset * kRadToDeg;
  out.rms_deg = signal::Rms(out.residual_deg);
  const std::vector<double> magnitude = Abs(out.residual_deg);
  out.p95_deg = signal::Percentile(magnitude, 95.0);
  out.max_deg = *std::max_element(magnitude.begin(), magnitude.end());
  return out;
}

SpeedMetrics SpeedAgainstReference(const std::vector<double>& t_s,
                                   const std::vector<double>& speed_mps,
                                   const std::vector<double>& ref_t_s,
                                   const std::vector<double>& ref_speed_mps) {
  SpeedMetrics out;
  const std::vector<double> at = signal::InterpolateAt(t_s, speed_mps, ref_t_s);
  std::vector<double> errors;
  errors.reserve(at.size());
  for (std::size_t i = 0; i < at.size(); ++i) {
    const double e = at[i] - ref_speed_mps[i];
    if (std::isfinite(e)) errors.push_back(e);
  }
  out.count = errors.size();
  out.rmse_mps = signal::Rms(errors);
  out.mean_error_mps = signal::Mean(errors);
  return out;
}

DriftMetrics DriftAgainstReference(const std::vector<double>& t_s,
                                   const std::vector<double>& east_m,
                                   const std::vector<double>& north_m,
                                   const std::vector<double>& ref_t_s,
                                   const std::vector<double>& ref_east_m,
                                   const std::vector<double>& ref_north_m, double start_s,
                                   const DriftOptions& options) {
  DriftMetrics out;
  out.horizons_s = options.horizons_s;
  out.error_m.assign(options.horizons_s.size(), kNaN);
  if (ref_t_s.empty() || t_s.empty() || !std::isfinite(start_s)) return out;
  auto error_at_fix = [&](std::size_t i) {
    const double e = signal::InterpolateOne(t_s, east_m, ref_t_s[i]);
    const double n = signal::InterpolateOne(t_s, north_m, ref_t_s[i]);
    return std::hypot(e - ref_east_m[i], n - ref_north_m[i]);
  };
  for (std::size_t h = 0; h < options.horizons_s.size(); ++h) {
    const double target = start_s + options.horizons_s[h];
    auto it = std::lower_bound(ref_t_s.begin(), ref_t_s.end(), target);
    std::size_t best = ref_t_s.size();
    double best_gap = options.max_time_mismatch_s;
    for (auto cand : {it, it == ref_t_s.begin() ? it : it - 1}) {
      if (cand == ref_t_s.end()) continue;
      const double gap = std::fabs(*cand - target);
      if (gap <= best_gap) {
        best_gap = gap;
        best = static_cast<std::size_t>(cand - ref_t_s.begin());
      }
    }
    if (best < ref_t_s.size()) out.error_m[h] = error_at_fix(best);
  }
  // Final: the last fix inside the estimate's span; distance: the reference path from start to it.
  std::size_t first = ref_t_s.size(), last = ref_t_s.size();
  for (std::size_t i = 0; i < ref_t_s.size(); ++i) {
    if (ref_t_s[i] < start_s || ref_t_s[i] < t_s.front() || ref_t_s[i] > t_s.back()) continue;
    if (first == ref_t_s.size()) first = i;
    last = i;
  }
  if (last == ref_t_s.size()) return out;
  double distance = 0.0;
  for (std::size_t i = first + 1; i <= last; ++i) {
    distance += std::hypot(ref_east_m[i] - ref_east_m[i - 1], ref_north_m[i] - ref_north_m[i - 1]);
  }
  out.final_time_s = ref_t_s[last] - start_s;
  out.final_error_m = error_at_fix(last);
  out.distance_m = distance;
  if (distance > 0.0) out.final_error_percent = 100.0 * out.final_error_m / distance;
  return out;
}

std::vector<OutageDurationMetrics> OutageErrors(const std::vector<double>& ref_t_s,
                                                const std::vector<double>& ref_east_m,
                                                const std::vector<double>& ref_north_m,
                                                const OutageEstimator& estimator,
                                                const OutageOptions& options) {
  std::vector<OutageDurationMetrics> out;
  if (ref_t_s.size() < 2 || !(options.spacing_s > 0.0)) return out;
  for (double duration : options.durations_s) {
    OutageDurationMetrics m;
    m.duration_s = duration;
    double sum_mean = 0.0, sum_max = 0.0, sum_final = 0.0, worst = 0.0;
    std::vector<double> query;
    for (double start = ref_t_s.front() + options.margin_s;
         start + duration <= ref_t_s.back() - options.margin_s; start += options.spacing_s) {
      const Outage outage{start, start + duration};
      auto begin = std::lower_bound(ref_t_s.begin(), ref_t_s.end(), outage.start_s);
      auto end = std::lower_bound(begin, ref_t_s.end(), outage.end_s);
      if (begin == end) continue;
      query.assign(begin, end);
      const std::vector<Position2d> estimate = estimator(outage, query);
      const std::size_t offset = static_cast<std::size_t>(begin - ref_t_s.begin());
      double sum = 0.0, max_error = 0.0, final_error = kNaN;
      std::size_t count = 0;
      for (std::size_t q = 0; q < query.size() && q < estimate.size(); ++q) {
        const double e = std::hypot(estimate[q].east_m - ref_east_m[offset + q],
                                    estimate[q].north_m - ref_north_m[offset + q]);
        if (!std::isfinite(e)) continue;
        sum += e;
        max_error = std::max(max_error, e);
        final_error = e;
        ++count;
      }
      if (count == 0) continue;
      ++m.outages;
      sum_mean += sum / static_cast<double>(count);
      sum_max += max_error;
      sum_final += final_error;
      worst = std::max(worst, max_error);
    }
    if (m.outages > 0) {
      const double k = static_cast<double>(m.outages);
      m.mean_error_m = sum_mean / k;
      m.mean_max_error_m = sum_max / k;
      m.mean_final_error_m = sum_final / k;
      m.max_error_m = worst;
    }
    out.push_back(m);
  }
  return out;
}

MagQuality MagnetometerQuality(const std::vector<double>& x_tesla,
                               const std::vector<double>& y_tesla, const std::vector<double>& t_s,
                               const std::vector<double>& mag_yaw_rad,
                               const std::vector<double>& reference_yaw_rad) {
  MagQuality out;
  std::vector<double> magnitude(x_tesla.size());
  for (std::size_t k = 0; k < x_tesla.size(); ++k)
    magnitude[k] = std::hypot(x_tesla[k], y_tesla[k]);
  out.mean_magnitude_tesla = signal::Mean(magnitude);
  out.cv = signal::StdDev(magnitude) / out.mean_magnitude_tesla;  // std(|m_h|) / mean(|m_h|)
  if (reference_yaw_rad.empty() || mag_yaw_rad.size() != reference_yaw_rad.size()) return out;
  // Least-squares line through d = yaw_mag - yaw_ref (both unwrapped): d ~ a + b t.
  const std::vector<double> mag = signal::Unwrap(mag_yaw_rad);
  const std::vector<double> ref = signal::Unwrap(reference_yaw_rad);
  double st = 0, sd = 0, stt = 0, std_ = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < mag.size(); ++k) {
    const double d = mag[k] - ref[k];
    if (!std::isfinite(d)) continue;
    st += t_s[k];
    sd += d;
    stt += t_s[k] * t_s[k];
    std_ += t_s[k] * d;
    ++n;
  }
  if (n < 2) return out;
  const double nn = static_cast<double>(n);
  const double denom = nn * stt - st * st;
  const double b = denom != 0.0 ? (nn * std_ - st * sd) / denom : 0.0;
  const double a = (sd - b * st) / nn;
  std::vector<double> residual_deg;
  residual_deg.reserve(n);
  for (std::size_t k = 0; k < mag.size(); ++k) {
    const double d = mag[k] - ref[k];
    if (std::isfinite(d)) residual_deg.push_back(WrapAngle(d - a - b * t_s[k]) * kRadToDeg);
  }
  out.heading_rms_deg = signal::Rms(residual_deg);
  return out;
}

TruthMetrics AgainstTruth(const Truth& truth, const std::vector<double>& t_s,
                          const std::vector<double>& yaw_rad, const std::vector<double>& speed_mps,
                          const std::vector<double>& east_m, const std::vector<double>& north_m) {
  TruthMetrics out;
  if (!yaw_rad.empty() && !truth.yaw_enu_rad.empty()) {
    const std::vector<double> yaw_at =
        signal::InterpolateAt(t_s, signal::Unwrap(yaw_rad), truth.t_s);
    std::vector<double> errors;
    errors.reserve(yaw_at.size());
    for (std::size_t i = 0; i < yaw_at.size(); ++i) {
      if (std::isfinite(yaw_at[i])) errors.push_back(WrapAngle(yaw_at[i] - truth.yaw_enu_rad[i]));
    }
    if (!errors.empty()) {
      double offset = 0.0;
      const std::vector<double> residual = RemoveOffsetDeg(errors, &offset);
      out.heading_offset_deg = offset * kRadToDeg;
      out.heading_rms_deg = signal::Rms(residual);
      out.heading_p95_deg = signal::Percentile(Abs(residual), 95.0);
    }
  }
  if (!speed_mps.empty() && !truth.speed_mps.empty()) {
    out.speed_rmse_mps = SpeedAgainstReference(t_s, speed_mps, truth.t_s, truth.speed_mps).rmse_mps;
  }
  if (!east_m.empty() && !truth.east_m.empty()) {
    const std::vector<double> e = signal::InterpolateAt(t_s, east_m, truth.t_s);
    const std::vector<double> n = signal::InterpolateAt(t_s, north_m, truth.t_s);
    std::vector<double> distance;
    distance.reserve(e.size());
    for (std::size_t i = 0; i < e.size(); ++i) {
      const double d = std::hypot(e[i] - truth.east_m[i], n[i] - truth.north_m[i]);
      if (std::isfinite(d)) {
        distance.push_back(d);
        out.position_final_m = d;
      }
    }
    out.position_rms_m = signal::Rms(distance);
  }
  return out;
}

}  // namespace nav::metrics
