// The Drive's samples as parallel arrays (struct of arrays), the form every closed-form step and
// metric works on. Times are seconds relative to a chosen origin (nav/core/time.h); vectors are in
// the vehicle frame (x forward, y left, z up), SI units.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "nav/closed_form/lanes.h"
#include "nav/core/drive.h"

namespace nav::closed_form {

struct ImuArrays {
  std::vector<double> t_s;
  std::vector<double> accel_x_mps2, accel_y_mps2, accel_z_mps2;
  std::vector<double> gyro_x_radps, gyro_y_radps;  // roll and pitch rates (FLU)
  std::vector<double> gyro_z_radps;                // yaw rate, left turn positive
  std::vector<double> gyro_norm_radps;
  std::vector<double> mag_x_tesla, mag_y_tesla;  // NaN where the log has no magnetometer
  std::vector<double> onboard_yaw_enu_rad;       // NaN where the log has none
  std::vector<double> onboard_pitch_rad;
  double median_dt_s = 0.0;  // median sample interval, set by ExtractImu (0: unknown)
  // ExtractImu's buffer of the sample intervals for the median (kept so a reused ImuArrays
  // allocates nothing); its order after the selection is unspecified.
  std::vector<double> interval_scratch_s;
  std::size_t size() const { return t_s.size(); }
  bool HasMag() const;      // any finite magnetometer sample
  bool HasOnboard() const;  // any finite onboard yaw
};

struct GpsArrays {
  std::vector<double> t_s;
  std::vector<double> east_m, north_m;  // UTM easting/northing minus those of the first fix
  double origin_easting_m = 0.0, origin_northing_m = 0.0;
  int utm_zone = 0;
  std::size_t skipped_non_finite = 0;      // fixes without a finite UTM position
  std::size_t skipped_zone_change = 0;     // fixes in another UTM zone than the first
  std::size_t skipped_non_increasing = 0;  // fixes whose time does not increase
  std::size_t size() const { return t_s.size(); }
};

// Times relative to t0_ns. Samples whose time does not increase are dropped (counted in the
// returned value's size difference; the loader has already ordered the series).
ImuArrays ExtractImu(const ImuSeries& imu, TimeNs t0_ns);
GpsArrays ExtractGps(const GpsSeries& gps, TimeNs t0_ns);
// Into *out, reusing its buffers (the pipeline's form: no allocation when run again).
void ExtractImu(const ImuSeries& imu, TimeNs t0_ns, ImuArrays* out);
// ExtractImu in two parts, as the pipeline runs it: the columns and the sample intervals
// (median_dt_s left as it was), on two threads when threads >= 2 (each writes one part of the
// samples; the same values as one thread), then the median interval. `beside`, when given, runs
// first on the first lane (the pipeline's calibration), which then takes fewer rows: the rows
// are split so that both lanes take about as long when beside() costs `beside_share` of one
// whole extraction. `cpu` receives the lanes' CPU times.
void ExtractImuColumns(const ImuSeries& imu, TimeNs t0_ns, int threads, ImuArrays* out,
                       LaneCpu* cpu = nullptr, const std::function<void()>& beside = nullptr,
                       double beside_share = 0.0);
void SetMedianInterval(ImuArrays* out);
void ExtractGps(const GpsSeries& gps, TimeNs t0_ns, GpsArrays* out);

}  // namespace nav::closed_form
