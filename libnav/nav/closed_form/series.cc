#include "nav/closed_form/series.h"

#include <algorithm>
#include <cmath>

#include "nav/closed_form/lanes.h"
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

namespace {

// Raw pointers to the columns: stores through them cannot alias the vectors' own pointers, so
// the loops keep them in registers.
struct ImuColumns {
  double *t, *ax, *ay, *az, *gx, *gy, *gz, *gn, *mx, *my, *yaw, *pitch;
  double* dt;  // dt[k - 1] = t[k] - t[k - 1]

  explicit ImuColumns(ImuArrays* out)
      : t(out->t_s.data()),
        ax(out->accel_x_mps2.data()),
        ay(out->accel_y_mps2.data()),
        az(out->accel_z_mps2.data()),
        gx(out->gyro_x_radps.data()),
        gy(out->gyro_y_radps.data()),
        gz(out->gyro_z_radps.data()),
        gn(out->gyro_norm_radps.data()),
        mx(out->mag_x_tesla.data()),
        my(out->mag_y_tesla.data()),
        yaw(out->onboard_yaw_enu_rad.data()),
        pitch(out->onboard_pitch_rad.data()),
        dt(out->interval_scratch_s.data()) {}

  // Sample s into row k (t_s of it: t).
  void Store(std::size_t k, const ImuSample& s, double t_s) const {
    t[k] = t_s;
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
  }
};

void ResizeColumns(ImuArrays* out, std::size_t n) {
  std::vector<double>* const columns[] = {
      &out->t_s,          &out->accel_x_mps2, &out->accel_y_mps2,        &out->accel_z_mps2,
      &out->gyro_x_radps, &out->gyro_y_radps, &out->gyro_z_radps,        &out->gyro_norm_radps,
      &out->mag_x_tesla,  &out->mag_y_tesla,  &out->onboard_yaw_enu_rad, &out->onboard_pitch_rad};
  for (std::vector<double>* column : columns) column->resize(n);
  out->interval_scratch_s.resize(n > 0 ? n - 1 : 0);
}

// Every sample, dropping those whose time does not increase; returns the samples kept.
std::size_t ExtractDropping(const ImuSeries& imu, TimeNs t0_ns, const ImuColumns& c) {
  std::size_t k = 0;
  TimeNs last_ns = 0;
  for (const ImuSample& s : imu.samples) {
    if (k > 0 && s.time_ns <= last_ns) continue;  // non-increasing time: dropped
    last_ns = s.time_ns;
    c.Store(k, s, NanosToSeconds(s.time_ns - t0_ns));
    if (k > 0) c.dt[k - 1] = c.t[k] - c.t[k - 1];  // the intervals of the median, in the same pass
    ++k;
  }
  return k;
}

// Samples [begin, end) into rows [begin, end), all kept; false when a sample's time does not
// increase on its predecessor's (then ExtractDropping must run instead). Reads no row another
// range writes: the interval at `begin` comes from the predecessor sample itself.
bool ExtractRangeKeepingAll(const ImuSeries& imu, TimeNs t0_ns, std::size_t begin, std::size_t end,
                            const ImuColumns& c) {
  const ImuSample* const samples = imu.samples.data();
  bool increasing = true;
  TimeNs last_ns = begin > 0 ? samples[begin - 1].time_ns : 0;
  double last_t = begin > 0 ? NanosToSeconds(last_ns - t0_ns) : 0.0;
  for (std::size_t k = begin; k < end; ++k) {
    const ImuSample& s = samples[k];
    increasing &= k == 0 || s.time_ns > last_ns;
    last_ns = s.time_ns;
    const double t = NanosToSeconds(s.time_ns - t0_ns);
    c.Store(k, s, t);
    if (k > 0) c.dt[k - 1] = t - last_t;
    last_t = t;
  }
  return increasing;
}

}  // namespace

void ExtractImuColumns(const ImuSeries& imu, TimeNs t0_ns, int threads, ImuArrays* out,
                       LaneCpu* cpu, const std::function<void()>& beside, double beside_share) {
  const std::size_t n = imu.size();
  ResizeColumns(out, n);
  const ImuColumns columns(out);
  // Two lanes only pay for the thread above a few thousand samples.
  constexpr std::size_t kMinSamplesForTwoThreads = 8192;
  if (threads >= 2 && n >= kMinSamplesForTwoThreads) {
    // Lane 1: beside() and rows [0, split); lane 2: rows [split, n). Equal when
    // share + split / n = 1 - split / n.
    const double first_rows = 0.5 * (1.0 - std::clamp(beside_share, 0.0, 0.9));
    const std::size_t split = static_cast<std::size_t>(first_rows * static_cast<double>(n));
    bool first_ok = false, second_ok = false;
    RunTwoLanes(
        threads,
        [&] {
          if (beside) beside();
          first_ok = ExtractRangeKeepingAll(imu, t0_ns, 0, split, columns);
        },
        [&] { second_ok = ExtractRangeKeepingAll(imu, t0_ns, split, n, columns); }, cpu);
    if (first_ok && second_ok) return;  // no sample to drop: every row is final
  } else if (beside) {
    beside();
  }
  ResizeColumns(out, ExtractDropping(imu, t0_ns, columns));
}

void SetMedianInterval(ImuArrays* out) {
  out->median_dt_s = signal::MedianOfIntervalsInPlace(&out->interval_scratch_s);
}

void ExtractImu(const ImuSeries& imu, TimeNs t0_ns, ImuArrays* out) {
  ExtractImuColumns(imu, t0_ns, 1, out);
  SetMedianInterval(out);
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
