#include "nav/metrics/closed_form_output.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numeric>

#include "nav/closed_form/lanes.h"
#include "nav/output/table_writer.h"
#include "nav/signal/signal.h"

namespace nav::metrics {

namespace {

std::vector<double> Flags(const std::vector<bool>& flags) {
  return std::vector<double>(flags.begin(), flags.end());
}

void WriteConstants(const closed_form::ClosedFormResult& r, const std::string& dir) {
  output::NameValueWriter c(dir, "constants.csv");
  // t0 as an exact decimal (a double holds today's Unix seconds to ~0.2 us only).
  char t0[output::kMaxNumberChars];
  c.AddText("t0_unix", std::string_view(t0, output::FormatSecondsExact(t0, r.t0_ns) - t0), "s");
  c.Add("gps_origin_easting", r.gps.origin_easting_m, "m");
  c.Add("gps_origin_northing", r.gps.origin_northing_m, "m");
  c.Add("gps_utm_zone", r.gps.utm_zone, "-");
  for (const MetricsRow& row : ClosedFormConstants(r)) c.Add(row.metric, row.value, row.unit);
  c.Close();
}

void WriteWarnings(const closed_form::ClosedFormResult& r, const std::string& dir) {
  output::BufferedFile file((std::filesystem::path(dir) / "warnings.txt").string(), 1 << 16);
  for (const Warning& w : r.warnings) {
    file.Append(w.code);
    file.Append(": ");
    file.Append(w.message);
    file.Append('\n');
  }
  file.Close();
}

}  // namespace

void WriteMetricsCsv(const MetricsTable& metrics, const std::string& dir) {
  output::CsvWriter csv(dir, "metrics.csv");
  for (const MetricsRow& row : metrics.rows) {
    csv.Text(row.group).Text(row.metric).Text(row.estimate).Number(row.value).Text(row.unit);
    csv.EndRow();
  }
  csv.Close();
}

std::vector<std::string> WriteClosedFormFiles(const closed_form::ClosedFormResult& r,
                                              const MetricsTable& metrics, const std::string& dir,
                                              int threads) {
  output::MakeFolder(dir);
  // Each file is a job with its size in values; the jobs run on two lanes of about equal size
  // (each file is written whole by one thread, so the files are the same on any thread count).
  struct Job {
    std::string name;
    double values = 0.0;
    std::function<void()> write;
  };
  std::vector<Job> jobs;
  auto add = [&](std::string name, std::size_t rows, std::size_t columns,
                 std::function<void()> write) {
    jobs.push_back({std::move(name), static_cast<double>(rows * columns), std::move(write)});
  };
  auto series = [&](const std::string& name, std::vector<const std::vector<double>*> columns) {
    const std::size_t rows = columns.empty() ? 0 : columns.front()->size();
    const std::size_t width = columns.size();
    add(name, rows, width,
        [&dir, name, columns = std::move(columns)] { output::WriteSeriesCsv(dir, name, columns); });
  };
  auto summary = [&] {
    add("constants.csv", 1, 1, [&] { WriteConstants(r, dir); });
    add("metrics.csv", 1, 1, [&] { WriteMetricsCsv(metrics, dir); });
    add("warnings.txt", 1, 1, [&] { WriteWarnings(r, dir); });
  };
  if (r.calibrated) {
    const auto& c = r.calibration;
    series("calibration.csv",
           {&r.circles.t_s, &r.circles.mag_x_tesla, &r.circles.mag_y_tesla, &c.hard_iron.x_tesla,
            &c.hard_iron.y_tesla, &c.soft_iron.x_tesla, &c.soft_iron.y_tesla});
  }
  // Series made here for the files; they live until every lane has finished.
  std::vector<double> stationary, w_start, w_end, w_bias, w_speed, yaw_aligned, gps_yaw;
  if (r.imu.size() < 2) {  // calibration only
    summary();
  } else {
    series("yaw.csv",
           {&r.imu.t_s, &r.mag_yaw.raw_yaw_enu_rad, &r.mag_yaw.calibrated_yaw_enu_rad,
            &r.gyro_yaw_rad, &r.complementary.yaw_enu_rad, &r.complementary.gyro_part_rad,
            &r.complementary.mag_part_rad, &r.onboard_yaw_rad});
    const auto& v = r.forward_velocity;
    stationary = Flags(r.stationary.stationary);
    series("forward_velocity.csv", {&r.imu.t_s, &r.imu.accel_x_mps2, &v.accel_aligned_mps2,
                                    &v.accel_corrected_mps2, &v.speed_raw_mps, &v.speed_offset_mps,
                                    &v.speed_mps, &stationary, &r.stationary.accel_std_mps2,
                                    &r.stationary.gyro_std_radps, &r.stationary.gps_speed_mps});
    for (std::size_t w = 0; w < r.stationary.windows.size(); ++w) {
      w_start.push_back(r.imu.t_s[r.stationary.windows[w].begin]);
      w_end.push_back(r.imu.t_s[r.stationary.windows[w].end - 1]);
      w_bias.push_back(w < v.window_accel_bias_mps2.size() ? v.window_accel_bias_mps2[w] : kNaN);
      w_speed.push_back(w < v.window_speed_offset_mps.size() ? v.window_speed_offset_mps[w] : kNaN);
    }
    series("stationary_windows.csv", {&w_start, &w_end, &w_bias, &w_speed});
    series("gps.csv", {&r.gps.t_s, &r.gps.east_m, &r.gps.north_m});
    series("gps_velocity.csv", {&r.gps_velocity.t_s, &r.gps_velocity.speed_mps,
                                &r.gps_velocity.course_enu_rad, &r.gps_velocity.dt_s});
    series("lateral.csv",
           {&r.imu.t_s, &r.imu.gyro_z_radps, &v.speed_mps, &r.lateral.omega_xdot_mps2,
            &r.imu.accel_y_mps2, &r.lateral.omega_dot_radps2, &r.lever_arm.x_c_samples_m});
    const auto& dr = r.dead_reckoning;
    series("dead_reckoning.csv", {&r.imu.t_s, &dr.ve_mps, &dr.vn_mps, &dr.east_m, &dr.north_m,
                                  &dr.east_aligned_m, &dr.north_aligned_m});
    summary();
    // The aligned track is rotated by phi: its heading is the dead-reckoning yaw + phi.
    yaw_aligned = r.DeadReckoningYawSeries();
    for (double& yaw : yaw_aligned) yaw += dr.rotation_rad;
    add("trajectory_dead_reckoning.tum", r.imu.t_s.size(), 5, [&] {
      output::WriteTum(dir, "trajectory_dead_reckoning.tum", r.t0_ns, r.imu.t_s,
                       r.dead_reckoning.east_aligned_m, r.dead_reckoning.north_aligned_m,
                       yaw_aligned);
    });
    // GPS as the reference trajectory, oriented by the course of the surrounding intervals.
    std::vector<double> course = r.gps_velocity.course_enu_rad;
    signal::UnwrapInPlace(course);
    signal::InterpolateAt(r.gps_velocity.t_s, course, r.gps.t_s, &gps_yaw);
    add("trajectory_gps.tum", r.gps.t_s.size(), 5, [&] {
      output::WriteTum(dir, "trajectory_gps.tum", r.t0_ns, r.gps.t_s, r.gps.east_m, r.gps.north_m,
                       gps_yaw);
    });
  }
  // Largest first, each to the lane with less so far.
  std::vector<std::size_t> order(jobs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return jobs[a].values > jobs[b].values; });
  std::vector<std::size_t> lanes[2];
  double lane_values[2] = {0.0, 0.0};
  for (const std::size_t j : order) {
    const int lane = lane_values[1] < lane_values[0] ? 1 : 0;
    lanes[lane].push_back(j);
    lane_values[lane] += jobs[j].values;
  }
  auto run_lane = [&](int lane) {
    return [&jobs, &lanes, lane] {
      for (const std::size_t j : lanes[lane]) jobs[j].write();
    };
  };
  closed_form::RunTwoLanes(threads <= 0 ? closed_form::DefaultPipelineThreads() : threads,
                           run_lane(0), run_lane(1));
  std::vector<std::string> written;
  for (const Job& job : jobs) written.push_back((std::filesystem::path(dir) / job.name).string());
  return written;
}

}  // namespace nav::metrics
