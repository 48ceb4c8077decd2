#include "nav/metrics/closed_form_metrics.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "nav/core/strings.h"
#include "nav/core/units.h"
#include "nav/signal/signal.h"

namespace nav::metrics {

using closed_form::ClosedFormResult;

double MetricsTable::Get(const std::string& group, const std::string& metric,
                         const std::string& estimate) const {
  for (const MetricsRow& row : rows) {
    if (row.group == group && row.metric == metric && row.estimate == estimate) return row.value;
  }
  return kNaN;
}

std::string MetricsTable::ToText() const {
  std::size_t w_group = 5, w_metric = 6, w_estimate = 8;
  for (const MetricsRow& r : rows) {
    w_group = std::max(w_group, r.group.size());
    w_metric = std::max(w_metric, r.metric.size());
    w_estimate = std::max(w_estimate, r.estimate.size());
  }
  std::ostringstream s;
  auto pad = [](const std::string& text, std::size_t width) {
    return text + std::string(width > text.size() ? width - text.size() : 0, ' ');
  };
  s << pad("group", w_group) << "  " << pad("metric", w_metric) << "  "
    << pad("estimate", w_estimate) << "  value\n";
  for (const MetricsRow& r : rows) {
    s << pad(r.group, w_group) << "  " << pad(r.metric, w_metric) << "  "
      << pad(r.estimate, w_estimate) << "  " << Significant(r.value) << ' ' << r.unit << '\n';
  }
  return s.str();
}

OutageEstimator DeadReckoningOutageEstimator(const ClosedFormResult& result) {
  return [&result](const Outage& outage, const std::vector<double>& t_s) {
    std::vector<Position2d> out(t_s.size());
    const closed_form::GpsArrays& gps = result.gps;
    const closed_form::DeadReckoningResult& dr = result.dead_reckoning;
    // Anchor: the last fix strictly before the outage.
    auto it = std::lower_bound(gps.t_s.begin(), gps.t_s.end(), outage.start_s);
    if (it == gps.t_s.begin()) return out;
    const std::size_t a = static_cast<std::size_t>(it - gps.t_s.begin()) - 1;
    const std::vector<double>& t = result.imu.t_s;
    const double e_a = signal::InterpolateOne(t, dr.east_m, gps.t_s[a]);
    const double n_a = signal::InterpolateOne(t, dr.north_m, gps.t_s[a]);
    const double c = std::cos(dr.rotation_rad), s = std::sin(dr.rotation_rad);
    for (std::size_t q = 0; q < t_s.size(); ++q) {
      // Binary search per query: an outage touches a few hundred of the drive's samples.
      const double de = signal::InterpolateOne(t, dr.east_m, t_s[q]) - e_a;
      const double dn = signal::InterpolateOne(t, dr.north_m, t_s[q]) - n_a;
      out[q].east_m = gps.east_m[a] + c * de - s * dn;  // g(t_a) + R(phi) (d(t) - d(t_a))
      out[q].north_m = gps.north_m[a] + s * de + c * dn;
    }
    return out;
  };
}

namespace {

void AddHeading(MetricsTable& table, const ClosedFormResult& r, const std::string& name,
                const std::vector<double>& yaw, const HeadingOptions& options) {
  const HeadingMetrics h =
      HeadingAgainstCourse(r.imu.t_s, yaw, r.gps_velocity.t_s, r.gps_velocity.course_enu_rad,
                           r.gps_velocity.speed_mps, options);
  table.Add("heading", "count", name, static_cast<double>(h.count), "-");
  table.Add("heading", "outliers", name, static_cast<double>(h.outliers), "-");
  table.Add("heading", "offset", name, h.offset_deg, "deg");
  table.Add("heading", "rms", name, h.rms_deg, "deg");
  table.Add("heading", "p95", name, h.p95_deg, "deg");
}

void AddMagQuality(MetricsTable& table, const ClosedFormResult& r) {
  if (!r.calibrated) return;
  const closed_form::ImuArrays& c = r.circles;
  // Reference yaw on the circles: the gyro integral (bias absorbed by the fitted drift).
  const std::vector<double> gyro = signal::CumulativeTrapezoid(c.t_s, c.gyro_z_radps);
  const closed_form::MagYawResult yaw =
      closed_form::MagnetometerYaw(c.mag_x_tesla, c.mag_y_tesla, r.calibration.calibration);
  const MagQuality raw =
      MagnetometerQuality(c.mag_x_tesla, c.mag_y_tesla, c.t_s, yaw.raw_yaw_enu_rad, gyro);
  const MagQuality hard = MagnetometerQuality(r.calibration.hard_iron.x_tesla,
                                              r.calibration.hard_iron.y_tesla, c.t_s, {}, {});
  const MagQuality cal = MagnetometerQuality(yaw.calibrated_x_tesla, yaw.calibrated_y_tesla, c.t_s,
                                             yaw.calibrated_yaw_enu_rad, gyro);
  table.Add("magnetometer", "circles_cv", "raw", raw.cv, "-");
  table.Add("magnetometer", "circles_cv", "hard_iron", hard.cv, "-");
  table.Add("magnetometer", "circles_cv", "calibrated", cal.cv, "-");
  table.Add("magnetometer", "circles_heading_rms_vs_gyro", "raw", raw.heading_rms_deg, "deg");
  table.Add("magnetometer", "circles_heading_rms_vs_gyro", "calibrated", cal.heading_rms_deg,
            "deg");
  if (r.has_mag) {
    const MagQuality drive_raw =
        MagnetometerQuality(r.imu.mag_x_tesla, r.imu.mag_y_tesla, r.imu.t_s, {}, {});
    const MagQuality drive_cal = MagnetometerQuality(
        r.mag_yaw.calibrated_x_tesla, r.mag_yaw.calibrated_y_tesla, r.imu.t_s, {}, {});
    table.Add("magnetometer", "drive_cv", "raw", drive_raw.cv, "-");
    table.Add("magnetometer", "drive_cv", "calibrated", drive_cal.cv, "-");
  }
}

}  // namespace

MetricsTable EvaluateClosedForm(const ClosedFormResult& r,
                                const ClosedFormMetricsOptions& options) {
  MetricsTable table;
  AddMagQuality(table, r);
  if (r.imu.size() < 2) return table;  // calibration only
  const bool has_gps = r.gps.size() >= 2;
  if (has_gps) {
    if (r.has_mag) {
      AddHeading(table, r, "mag_raw", r.mag_yaw.raw_yaw_enu_rad, options.heading);
      AddHeading(table, r, "mag_calibrated", r.mag_yaw.calibrated_yaw_enu_rad, options.heading);
    }
    AddHeading(table, r, "gyro", r.gyro_yaw_rad, options.heading);
    AddHeading(table, r, "complementary", r.complementary.yaw_enu_rad, options.heading);
    if (r.has_onboard) AddHeading(table, r, "onboard", r.onboard_yaw_rad, options.heading);

    // Against the plausible GPS intervals only (the heading metric's outlier rule).
    const std::vector<bool> plausible = PlausibleGpsIntervals(
        r.gps_velocity.t_s, r.gps_velocity.speed_mps, options.heading.max_speed_change_mps2);
    std::vector<double> ref_t, ref_v;
    for (std::size_t i = 0; i < plausible.size(); ++i) {
      if (!plausible[i]) continue;
      ref_t.push_back(r.gps_velocity.t_s[i]);
      ref_v.push_back(r.gps_velocity.speed_mps[i]);
    }
    const SpeedMetrics speed =
        SpeedAgainstReference(r.imu.t_s, r.forward_velocity.speed_mps, ref_t, ref_v);
    table.Add("speed", "gps_outlier_intervals", "gps",
              static_cast<double>(plausible.size() - ref_t.size()), "-");
    table.Add("speed", "rmse", "accelerometer", speed.rmse_mps, "m/s");
    table.Add("speed", "mean_error", "accelerometer", speed.mean_error_mps, "m/s");
    table.Add("speed", "count", "accelerometer", static_cast<double>(speed.count), "-");
  }
  table.Add("speed", "stationary_windows", "accelerometer",
            static_cast<double>(r.stationary.windows.size()), "-");
  if (has_gps && r.dead_reckoning.aligned) {
    const closed_form::DeadReckoningResult& dr = r.dead_reckoning;
    const double start = std::isfinite(dr.alignment_end_s) ? dr.alignment_end_s : r.gps.t_s.front();
    const DriftMetrics drift =
        DriftAgainstReference(r.imu.t_s, dr.east_aligned_m, dr.north_aligned_m, r.gps.t_s,
                              r.gps.east_m, r.gps.north_m, start, options.drift);
    for (std::size_t h = 0; h < drift.horizons_s.size(); ++h) {
      table.Add("dead_reckoning", "error_at_" + Significant(drift.horizons_s[h]) + "s", "dr",
                drift.error_m[h], "m");
    }
    table.Add("dead_reckoning", "final_error", "dr", drift.final_error_m, "m");
    table.Add("dead_reckoning", "distance", "dr", drift.distance_m, "m");
    table.Add("dead_reckoning", "final_error_percent", "dr", drift.final_error_percent, "%");
  }
  if (has_gps) {
    const std::vector<OutageDurationMetrics> outages = OutageErrors(
        r.gps.t_s, r.gps.east_m, r.gps.north_m, DeadReckoningOutageEstimator(r), options.outage);
    for (const OutageDurationMetrics& m : outages) {
      const std::string name = "outage_" + Significant(m.duration_s) + "s";
      table.Add("gps_outage", name + "_count", "dr", static_cast<double>(m.outages), "-");
      table.Add("gps_outage", name + "_mean", "dr", m.mean_error_m, "m");
      table.Add("gps_outage", name + "_max", "dr", m.max_error_m, "m");
    }
  }
  return table;
}

std::vector<MetricsRow> ClosedFormConstants(const ClosedFormResult& r) {
  std::vector<MetricsRow> rows;
  auto add = [&rows](const std::string& name, double value, const std::string& unit) {
    rows.push_back({"constant", name, "closed_form", value, unit});
  };
  const closed_form::MagCalibrationResult& c = r.calibration;
  add("hard_iron_x", c.calibration.center_x_tesla, "T");
  add("hard_iron_y", c.calibration.center_y_tesla, "T");
  add("soft_iron_major_radius", r.calibrated ? c.soft_iron.major_radius_tesla : kNaN, "T");
  add("soft_iron_minor_radius", r.calibrated ? c.soft_iron.minor_radius_tesla : kNaN, "T");
  add("soft_iron_theta", c.calibration.theta_rad * kRadToDeg, "deg");
  add("soft_iron_sigma", c.calibration.sigma, "-");
  add("initial_yaw", r.initial_yaw_rad * kRadToDeg, "deg");
  add("mean_pitch", r.forward_velocity.mean_pitch_rad * kRadToDeg, "deg");
  add("accel_x_offset", r.forward_velocity.accel_offset_mps2, "m/s^2");
  add("x_c_mean", r.lever_arm.x_c_m, "m");
  add("x_c_count", static_cast<double>(r.lever_arm.count), "-");
  add("x_c_std", r.lever_arm.std_m, "m");
  add("x_c_median", r.lever_arm.median_m, "m");
  add("x_c_least_squares", r.lever_arm.least_squares_m, "m");
  add("lateral_rms_difference", r.lateral.rms_difference_mps2, "m/s^2");
  add("alignment_rotation", r.dead_reckoning.rotation_rad * kRadToDeg, "deg");
  add("alignment_offset_east", r.dead_reckoning.offset_east_m, "m");
  add("alignment_offset_north", r.dead_reckoning.offset_north_m, "m");
  add("alignment_start", r.dead_reckoning.alignment_start_s, "s");
  add("alignment_end", r.dead_reckoning.alignment_end_s, "s");
  add("imu_rate", r.imu_rate_hz, "Hz");
  add("gps_rate", r.gps_rate_hz, "Hz");
  return rows;
}

}  // namespace nav::metrics
