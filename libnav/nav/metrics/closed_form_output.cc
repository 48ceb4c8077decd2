#include "nav/metrics/closed_form_output.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "nav/core/error.h"
#include "nav/signal/signal.h"

namespace nav::metrics {

namespace {

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

File Open(const std::string& path) {
  File file(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!file) throw FileError(path, "cannot open for writing");
  return file;
}

void Finish(const File& file, const std::string& path) {
  if (std::fflush(file.get()) != 0 || std::ferror(file.get()))
    throw FileError(path, "write failed");
}

void WriteNumber(std::FILE* f, double v) {
  if (std::isfinite(v)) {
    std::fprintf(f, "%.10g", v);
  } else {
    std::fputs("nan", f);
  }
}

std::vector<double> Flags(const std::vector<bool>& flags) {
  return std::vector<double>(flags.begin(), flags.end());
}

template <typename PathFn>
void WriteSummaryFiles(const closed_form::ClosedFormResult& r, const MetricsTable& metrics,
                       PathFn& path) {
  {
    const std::string p = path("constants.csv");
    File file = Open(p);
    std::fprintf(file.get(), "name,value,unit\n");
    std::fprintf(file.get(), "t0_unix,%lld.%09lld,s\n",
                 static_cast<long long>(r.t0_ns / kNanosPerSecond),
                 static_cast<long long>(r.t0_ns % kNanosPerSecond));
    std::fprintf(file.get(), "gps_origin_easting,%.3f,m\ngps_origin_northing,%.3f,m\n",
                 r.gps.origin_easting_m, r.gps.origin_northing_m);
    std::fprintf(file.get(), "gps_utm_zone,%d,-\n", r.gps.utm_zone);
    for (const MetricsRow& row : ClosedFormConstants(r)) {
      std::fprintf(file.get(), "%s,", row.metric.c_str());
      WriteNumber(file.get(), row.value);
      std::fprintf(file.get(), ",%s\n", row.unit.c_str());
    }
    Finish(file, p);
  }
  {
    const std::string p = path("metrics.csv");
    File file = Open(p);
    std::fputs(metrics.ToCsv().c_str(), file.get());
    Finish(file, p);
  }
  {
    const std::string p = path("warnings.txt");
    File file = Open(p);
    for (const Warning& w : r.warnings) {
      std::fprintf(file.get(), "%s: %s\n", w.code.c_str(), w.message.c_str());
    }
    Finish(file, p);
  }
}

}  // namespace

void WriteColumnsCsv(const std::string& path, const std::vector<std::string>& names,
                     const std::vector<const std::vector<double>*>& columns) {
  File file = Open(path);
  std::FILE* f = file.get();
  for (std::size_t c = 0; c < names.size(); ++c) {
    std::fputs(names[c].c_str(), f);
    std::fputc(c + 1 < names.size() ? ',' : '\n', f);
  }
  std::size_t rows = 0;
  for (const auto* column : columns) rows = std::max(rows, column->size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      WriteNumber(f, r < columns[c]->size() ? (*columns[c])[r] : NAN);
      std::fputc(c + 1 < columns.size() ? ',' : '\n', f);
    }
  }
  Finish(file, path);
}

std::vector<std::string> WriteClosedFormFiles(const closed_form::ClosedFormResult& r,
                                              const MetricsTable& metrics, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw FileError(dir, "cannot create output folder: " + ec.message());
  std::vector<std::string> written;
  auto path = [&](const std::string& name) {
    written.push_back((std::filesystem::path(dir) / name).string());
    return written.back();
  };
  if (r.calibrated) {
    const auto& c = r.calibration;
    WriteColumnsCsv(
        path("calibration.csv"),
        {"t_s", "mag_x_raw_T", "mag_y_raw_T", "mag_x_hard_iron_T", "mag_y_hard_iron_T",
         "mag_x_calibrated_T", "mag_y_calibrated_T"},
        {&r.circles.t_s, &r.circles.mag_x_tesla, &r.circles.mag_y_tesla, &c.hard_iron.x_tesla,
         &c.hard_iron.y_tesla, &c.soft_iron.x_tesla, &c.soft_iron.y_tesla});
  }
  if (r.imu.size() < 2) {  // calibration only
    WriteSummaryFiles(r, metrics, path);
    return written;
  }
  WriteColumnsCsv(
      path("yaw.csv"),
      {"t_s", "yaw_mag_raw_rad", "yaw_mag_calibrated_rad", "yaw_gyro_rad", "yaw_complementary_rad",
       "cf_gyro_part_rad", "cf_mag_part_rad", "yaw_onboard_rad"},
      {&r.imu.t_s, &r.mag_yaw.raw_yaw_enu_rad, &r.mag_yaw.calibrated_yaw_enu_rad, &r.gyro_yaw_rad,
       &r.complementary.yaw_enu_rad, &r.complementary.gyro_part_rad, &r.complementary.mag_part_rad,
       &r.onboard_yaw_rad});
  const auto& v = r.forward_velocity;
  const std::vector<double> stationary = Flags(r.stationary.stationary);
  WriteColumnsCsv(
      path("forward_velocity.csv"),
      {"t_s", "accel_x_mps2", "accel_aligned_mps2", "accel_corrected_mps2", "speed_raw_mps",
       "speed_offset_removed_mps", "speed_mps", "stationary", "accel_x_std_mps2", "gyro_std_radps",
       "gps_speed_mps"},
      {&r.imu.t_s, &r.imu.accel_x_mps2, &v.accel_aligned_mps2, &v.accel_corrected_mps2,
       &v.speed_raw_mps, &v.speed_offset_mps, &v.speed_mps, &stationary,
       &r.stationary.accel_std_mps2, &r.stationary.gyro_std_radps, &r.stationary.gps_speed_mps});
  std::vector<double> w_start, w_end, w_bias, w_speed;
  for (std::size_t w = 0; w < r.stationary.windows.size(); ++w) {
    w_start.push_back(r.imu.t_s[r.stationary.windows[w].begin]);
    w_end.push_back(r.imu.t_s[r.stationary.windows[w].end - 1]);
    w_bias.push_back(w < v.window_accel_bias_mps2.size() ? v.window_accel_bias_mps2[w] : NAN);
    w_speed.push_back(w < v.window_speed_offset_mps.size() ? v.window_speed_offset_mps[w] : NAN);
  }
  WriteColumnsCsv(path("stationary_windows.csv"),
                  {"start_s", "end_s", "accel_bias_mps2", "speed_offset_mps"},
                  {&w_start, &w_end, &w_bias, &w_speed});
  WriteColumnsCsv(path("gps.csv"), {"t_s", "east_m", "north_m"},
                  {&r.gps.t_s, &r.gps.east_m, &r.gps.north_m});
  WriteColumnsCsv(path("gps_velocity.csv"), {"t_s", "speed_mps", "course_enu_rad", "dt_s"},
                  {&r.gps_velocity.t_s, &r.gps_velocity.speed_mps, &r.gps_velocity.course_enu_rad,
                   &r.gps_velocity.dt_s});
  WriteColumnsCsv(path("lateral.csv"),
                  {"t_s", "omega_radps", "speed_mps", "omega_xdot_mps2", "y_obs_mps2",
                   "omega_dot_radps2", "x_c_sample_m"},
                  {&r.imu.t_s, &r.imu.gyro_z_radps, &v.speed_mps, &r.lateral.omega_xdot_mps2,
                   &r.imu.accel_y_mps2, &r.lateral.omega_dot_radps2, &r.lever_arm.x_c_samples_m});
  const auto& dr = r.dead_reckoning;
  WriteColumnsCsv(
      path("dead_reckoning.csv"),
      {"t_s", "ve_mps", "vn_mps", "east_m", "north_m", "east_aligned_m", "north_aligned_m"},
      {&r.imu.t_s, &dr.ve_mps, &dr.vn_mps, &dr.east_m, &dr.north_m, &dr.east_aligned_m,
       &dr.north_aligned_m});
  WriteSummaryFiles(r, metrics, path);
  // The aligned track is rotated by phi: its heading is the dead-reckoning yaw + phi.
  std::vector<double> yaw_aligned = r.DeadReckoningYawSeries();
  for (double& yaw : yaw_aligned) yaw += dr.rotation_rad;
  WriteTum(path("trajectory_dead_reckoning.tum"), r.t0_ns, r.imu.t_s, dr.east_aligned_m,
           dr.north_aligned_m, yaw_aligned);
  // GPS as the reference trajectory, oriented by the course of the surrounding intervals.
  std::vector<double> course = r.gps_velocity.course_enu_rad;
  signal::UnwrapInPlace(course);
  std::vector<double> gps_yaw;
  signal::InterpolateAt(r.gps_velocity.t_s, course, r.gps.t_s, &gps_yaw);
  WriteTum(path("trajectory_gps.tum"), r.t0_ns, r.gps.t_s, r.gps.east_m, r.gps.north_m, gps_yaw);
  return written;
}

}  // namespace nav::metrics
