#include "nav/solvers/optimise_pipeline.h"

#include <algorithm>
#include <cmath>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"

namespace nav::solvers {

TimeWindow ParseOutageWindow(const std::string& text) {
  const auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    const TimeWindow window{std::stod(text.substr(0, colon)), std::stod(text.substr(colon + 1))};
    if (!(window.end_s > window.start_s)) throw std::invalid_argument("empty");
    return window;
  } catch (const std::exception&) {
    throw Error("bad --outage '" + text + "': expected START:END in seconds, END > START");
  }
}

GpsMode ParseGpsMode(const std::string& name) {
  if (name == "all") return GpsMode::kAll;
  if (name == "outages") return GpsMode::kOutages;
  if (name == "none") return GpsMode::kNone;
  throw Error("unknown --gps-mode '" + name + "': expected all, outages or none");
}

void CheckOptimiseSettings(const OptimiseSettings& o) {
  ParseGpsMode(o.gps_mode);
  for (const auto& text : o.outages) ParseOutageWindow(text);
  ParseMagFitType(o.mag_fit);
  MakeSolverOptions(o.solver);
}

namespace {

// 1. Magnetometer calibration on the circles, started from the closed-form calibration (with the
// true-angle rule and rotate-back).
void CalibrateMagnetometer(const Drive& circles, const OptimiseSettings& o, OptimiseResult* r) {
  for (const auto& s : circles.imu.samples) {
    if (s.has_mag()) r->circle_xy_tesla.push_back(s.mag_tesla.head<2>());
  }
  MagCalibrationOptions mag_options;
  mag_options.fit_type = ParseMagFitType(o.mag_fit);
  mag_options.noise_density_tesla_per_sqrt_hz = o.mag_noise_density;
  mag_options.sample_interval_s = 1.0 / std::max(circles.metadata.imu.rate_hz, 1e-3);
  mag_options.loss = o.mag_loss;
  mag_options.solver = o.solver;
  mag_options.solver.linear_solver = "dense_qr";
  std::vector<double> circle_x, circle_y;
  for (const auto& m : r->circle_xy_tesla) circle_x.push_back(m.x()), circle_y.push_back(m.y());
  const closed_form::SoftIronOptions closed_options{closed_form::SoftIronAngleRule::kAtan2, true};
  r->closed_form_mag =
      closed_form::CalibrateMagnetometer(circle_x, circle_y, closed_options).calibration;
  r->mag = FitMagEllipse(r->circle_xy_tesla, mag_options,
                         InitialFromClosedForm(r->closed_form_mag, r->circle_xy_tesla));
}

// The drive as plain series; GPS in ENU about its first fix, GPS speed between consecutive fixes.
void ExtractSeries(const Drive& drive, OptimiseResult* r) {
  const auto& imu = drive.imu.samples;
  r->t0_ns = imu.front().time_ns;
  r->imu_dt_s = 1.0 / std::max(drive.metadata.imu.rate_hz, 1e-3);
  for (const auto& s : imu) {
    r->t_s.push_back(NanosToSeconds(s.time_ns - r->t0_ns));
    r->gyro_z_radps.push_back(s.gyro_radps.z());
    r->accel_x_mps2.push_back(s.accel_mps2.x());
    r->accel_y_mps2.push_back(s.accel_mps2.y());
    r->gyro_x_radps.push_back(s.gyro_radps.x());
    r->gyro_y_radps.push_back(s.gyro_radps.y());
    r->mag_yaw_enu_rad.push_back(
        s.has_mag() ? CalibratedYawEnu(r->mag.calibration, Eigen::Vector2d(s.mag_tesla.head<2>()))
                    : kNaN);
  }
  if (!drive.gps.empty()) {
    const auto& first = drive.gps.fixes.front();
    const LocalEnu enu(first.latitude_deg, first.longitude_deg, first.altitude_m);
    r->gps_origin_lla = {first.latitude_deg, first.longitude_deg, first.altitude_m};
    for (const auto& fix : drive.gps.fixes) {
      const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg,
                                            std::isfinite(fix.altitude_m) ? fix.altitude_m : 0.0);
      r->gps.push_back({NanosToSeconds(fix.time_ns - r->t0_ns), p.head<2>(), fix.hdop});
    }
    for (std::size_t i = 1; i < r->gps.size(); ++i) {
      const double span = r->gps[i].time_s - r->gps[i - 1].time_s;
      if (span > 0.0 && span < 3.0) {
        r->gps_speed.push_back({0.5 * (r->gps[i].time_s + r->gps[i - 1].time_s),
                                (r->gps[i].enu_m - r->gps[i - 1].enu_m).norm() / span});
      }
    }
  }
  // Stops: a quiet accelerometer and gyro, and GPS speed below 0.5 m/s where GPS exists.
  r->stationary = DetectStationary(r->t_s, r->accel_x_mps2, r->gyro_z_radps, 1.0, 0.05, 0.01);
  for (std::size_t k = 0, g = 0; k < r->t_s.size() && !r->gps_speed.empty(); ++k) {
    while (g + 1 < r->gps_speed.size() && r->gps_speed[g + 1].time_s <= r->t_s[k]) ++g;
    if (r->gps_speed[g].speed_mps > 0.5) r->stationary[k] = false;
  }
}

// 4. Lever arm from the lateral accelerometer, the yaw rate and the speed of 3.
void EstimateLever(const OptimiseSettings& o, OptimiseResult* r) {
  for (double time : r->t_s) r->speed_series_mps.push_back(r->speed.SpeedAt(time));
  LeverArmOptions lever_options;
  lever_options.sample_interval_s = r->imu_dt_s;
  const int half_window =
      std::max(1, static_cast<int>(std::lround(o.lever_arm_window_s / r->imu_dt_s)));
  r->lever_samples = LeverArmSamplesFromSeries(r->t_s, r->gyro_z_radps, r->speed_series_mps,
                                               r->accel_y_mps2, half_window);
  const auto& samples = r->lever_samples;
  try {
    r->lever = EstimateLeverArm(samples, lever_options);
    r->lever_mean_of_ratio_m = LeverArmMeanOfRatio(samples, 1e-3);
  } catch (const Error& error) {
    r->lever_message = error.what();
  }
}

// Step 1 from the circles, or the calibration given when there are none.
OptimiseResult Run(const Drive* circles, const MagCalibration2d* given, const Drive& drive,
                   const OptimiseSettings& o) {
  CheckOptimiseSettings(o);
  if (drive.imu.size() < 2) throw Error("the drive has fewer than 2 IMU samples");
  OptimiseResult r;
  if (circles != nullptr) {
    CalibrateMagnetometer(*circles, o, &r);
  } else {
    r.mag.calibration = *given;
  }
  ExtractSeries(drive, &r);

  // 2. Yaw and gyro bias.
  YawSmootherOptions yaw_options;
  yaw_options.keyframe_stride = o.keyframe_stride;
  yaw_options.mag_sample_interval_s = r.imu_dt_s;
  yaw_options.heading_offset_rad = -o.declination_deg * M_PI / 180.0;
  yaw_options.mag_loss = o.heading_loss;
  yaw_options.solver = o.solver;
  r.yaw = SmoothYaw({r.t_s, r.gyro_z_radps, r.mag_yaw_enu_rad}, yaw_options);

  // 3. Forward speed and accelerometer bias.
  AccelBiasOptions speed_options;
  speed_options.keyframe_stride = o.keyframe_stride;
  speed_options.gps_loss = o.gps_loss;
  speed_options.solver = o.solver;
  r.speed = EstimateSpeedAndBias({r.t_s, r.accel_x_mps2, r.stationary, r.gps_speed}, speed_options);

  EstimateLever(o, &r);

  // 5. Joint smoother.
  JointSmootherOptions& joint_options = r.joint_options;
  joint_options.keyframe_stride = o.keyframe_stride;
  joint_options.mag_sample_interval_s = r.imu_dt_s;
  joint_options.heading_offset_initial_rad = yaw_options.heading_offset_rad;
  joint_options.gps_sigma_m = o.gps_sigma_m;
  joint_options.gps_loss = o.gps_loss;
  joint_options.mag_loss = o.heading_loss;
  joint_options.gps_mode = ParseGpsMode(o.gps_mode);
  for (const auto& text : o.outages) joint_options.outages.push_back(ParseOutageWindow(text));
  joint_options.gps_latency_s = 0.0;  // estimated (the GPS time offset)
  joint_options.lever_arm_initial_m = r.lever ? r.lever->x_c_m : 0.0;
  joint_options.solver = o.solver;
  r.joint = SmoothDrive(r.JointInput(), joint_options);
  return r;
}

}  // namespace

OptimiseResult RunOptimisePipeline(const Drive& circles, const Drive& drive,
                                   const OptimiseSettings& o) {
  return Run(&circles, nullptr, drive, o);
}

OptimiseResult RunOptimisePipeline(const MagCalibration2d& calibration, const Drive& drive,
                                   const OptimiseSettings& o) {
  return Run(nullptr, &calibration, drive, o);
}

}  // namespace nav::solvers
