// nav optimise --calibration CIRCLES... --drive DRIVE... --out DIR: the Ceres problems of
// nav::solvers on a circles recording and a drive (docs/solvers.md):
//   1. magnetometer calibration on the circles (2D, horizontal components), started from the
//      closed-form (report) calibration, both written side by side,
//   2. yaw + gyro bias (gyro and calibrated magnetometer),
//   3. forward speed + accelerometer bias segments (stops, GPS speed),
//   4. lever arm x_c (lateral accelerometer, yaw rate, the speed of 3),
//   5. the joint planar smoother (GPS, all / outages / none).
// Writes mag_calibration.txt, lever_arm.txt, yaw.csv, speed.csv, trajectory.csv,
// trajectory.tum (TUM: time x y z qx qy qz qw, ENU about the first GPS fix) and summary.txt
// (every Ceres summary).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.h"
#include "nav/closed_form/magnetometer.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/io/load.h"
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/lever_arm.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/yaw_smoother.h"

namespace nav::cli {
namespace {

using solvers::LossSettings;

struct OptimiseOptions {
  std::vector<std::string> calibration_files;
  std::vector<std::string> drive_files;
  std::string out_dir;
  std::string mag_fit = "auto";
  double mag_noise_density = 1.4e-8;
  LossSettings mag_loss{"huber", 3.0};
  LossSettings heading_loss{"cauchy", 2.0};
  LossSettings gps_loss{"huber", 2.0};
  double declination_deg = -14.0;
  int keyframe_stride = 8;
  double gps_sigma_m = 2.0;
  std::string gps_mode = "all";
  std::vector<std::string> outages;  // "START:END" seconds from the drive's first IMU sample
  solvers::SolverSettings solver;
};

std::ofstream OpenOut(const std::string& dir, const std::string& name) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot open for writing");
  out << std::setprecision(10);
  return out;
}

solvers::TimeWindow ParseOutage(const std::string& text) {
  const auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    const solvers::TimeWindow window{std::stod(text.substr(0, colon)),
                                     std::stod(text.substr(colon + 1))};
    if (!(window.end_s > window.start_s)) throw std::invalid_argument("empty");
    return window;
  } catch (const std::exception&) {
    throw Error("bad --outage '" + text + "': expected START:END in seconds, END > START");
  }
}

template <int kDim>
void WriteMagCalibration(std::ostream& out, const solvers::MagCalibrationResult<kDim>& r) {
  out << "fit_type " << solvers::MagFitTypeName(r.fit_type) << "\n";
  out << "hard_iron_tesla " << r.calibration.hard_iron_tesla.transpose() << "\n";
  out << "soft_iron\n" << r.calibration.soft_iron << "\n";
  out << "field_tesla " << r.calibration.field_tesla << "\n";
  out << "samples " << r.samples << " outliers " << r.outliers << " rms_distance_tesla "
      << r.rms_distance_tesla << " variance_factor " << r.variance_factor << "\n";
  for (const auto& c : r.candidates) {
    out << "candidate " << solvers::MagFitTypeName(c.fit_type) << " bic " << c.bic
        << " rms_distance_tesla " << c.rms_distance_tesla << " free_parameters "
        << c.free_parameters << "\n";
  }
  out << "observability " << r.observability.message << "\n";
  out << "covariance (" << r.covariance_message << ")";
  for (const auto& name : r.parameter_names) out << " " << name;
  out << "\n";
  if (r.covariance) out << *r.covariance << "\n";
}

solvers::GpsMode ParseGpsMode(const std::string& name) {
  if (name == "all") return solvers::GpsMode::kAll;
  if (name == "outages") return solvers::GpsMode::kOutages;
  if (name == "none") return solvers::GpsMode::kNone;
  throw Error("unknown --gps-mode '" + name + "': expected all, outages or none");
}

int Optimise(const OptimiseOptions& o, const LoadOptions& load) {
  // Option errors first, before anything is loaded or written.
  const solvers::GpsMode gps_mode = ParseGpsMode(o.gps_mode);
  std::vector<solvers::TimeWindow> outages;
  for (const auto& text : o.outages) outages.push_back(ParseOutage(text));
  solvers::ParseMagFitType(o.mag_fit);
  solvers::MakeSolverOptions(o.solver);
  std::filesystem::create_directories(o.out_dir);
  std::ofstream summary = OpenOut(o.out_dir, "summary.txt");

  // 1. Magnetometer calibration on the circles.
  const Drive circles = LoadDrive(o.calibration_files, load);
  std::vector<Eigen::Vector2d> circle_xy;
  for (const auto& s : circles.imu.samples) {
    if (s.has_mag()) circle_xy.push_back(s.mag_tesla.head<2>());
  }
  solvers::MagCalibrationOptions mag_options;
  mag_options.fit_type = solvers::ParseMagFitType(o.mag_fit);
  mag_options.noise_density_tesla_per_sqrt_hz = o.mag_noise_density;
  mag_options.sample_interval_s = 1.0 / std::max(circles.metadata.imu.rate_hz, 1e-3);
  mag_options.loss = o.mag_loss;
  mag_options.solver = o.solver;
  mag_options.solver.linear_solver = "dense_qr";
  // Started from the closed-form (report) calibration, with the true-angle rule and rotate-back.
  std::vector<double> circle_x, circle_y;
  for (const auto& m : circle_xy) circle_x.push_back(m.x()), circle_y.push_back(m.y());
  const closed_form::SoftIronOptions closed_options{closed_form::SoftIronAngleRule::kAtan2, true};
  const closed_form::MagCalibration closed =
      closed_form::CalibrateMagnetometer(circle_x, circle_y, closed_options).calibration;
  const auto mag = solvers::FitMagEllipse(circle_xy, mag_options,
                                          solvers::InitialFromClosedForm(closed, circle_xy));
  std::ofstream mag_out = OpenOut(o.out_dir, "mag_calibration.txt");
  WriteMagCalibration(mag_out, mag);
  // Side by side: the spread of the calibrated radius (std / mean over the circles; 0 for a
  // perfect calibration) of the closed-form map and of the optimised one.
  auto radius_spread = [&](auto correct) {
    double sum = 0.0, sum_sq = 0.0;
    for (const auto& m : circle_xy) {
      const double r = correct(m);
      sum += r, sum_sq += r * r;
    }
    const double n = static_cast<double>(circle_xy.size());
    return std::sqrt(std::max(sum_sq / n - (sum / n) * (sum / n), 0.0)) / (sum / n);
  };
  mag_out << "closed_form centre_tesla " << closed.center_x_tesla << " " << closed.center_y_tesla
          << " theta_rad " << closed.theta_rad << " sigma " << closed.sigma << "\n";
  mag_out << "radius_spread closed_form " << radius_spread([&](const Eigen::Vector2d& m) {
    double x = 0.0, y = 0.0;
    closed.Apply(m.x(), m.y(), &x, &y);
    return std::hypot(x, y);
  }) << " optimised "
          << radius_spread(
                 [&](const Eigen::Vector2d& m) { return mag.calibration.Correct(m).norm(); })
          << "\n";
  summary << "[magnetometer]\n" << mag.summary.BriefReport() << "\n";

  // The drive as plain series.
  const Drive drive = LoadDrive(o.drive_files, load);
  if (drive.imu.size() < 2) throw Error("the drive has fewer than 2 IMU samples");
  const auto& imu = drive.imu.samples;
  const TimeNs t0 = imu.front().time_ns;
  const double dt = 1.0 / std::max(drive.metadata.imu.rate_hz, 1e-3);
  std::vector<double> t, gyro_z, accel_x, accel_y, mag_yaw;
  for (const auto& s : imu) {
    t.push_back(NanosToSeconds(s.time_ns - t0));
    gyro_z.push_back(s.gyro_radps.z());
    accel_x.push_back(s.accel_mps2.x());
    accel_y.push_back(s.accel_mps2.y());
    mag_yaw.push_back(s.has_mag() ? solvers::CalibratedYawEnu(
                                        mag.calibration, Eigen::Vector2d(s.mag_tesla.head<2>()))
                                  : kNaN);
  }
  std::vector<solvers::PlanarGpsFix> gps;
  std::vector<solvers::SpeedFix> gps_speed;
  if (!drive.gps.empty()) {
    const auto& first = drive.gps.fixes.front();
    const LocalEnu enu(first.latitude_deg, first.longitude_deg, first.altitude_m);
    for (const auto& fix : drive.gps.fixes) {
      const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg,
                                            std::isfinite(fix.altitude_m) ? fix.altitude_m : 0.0);
      gps.push_back({NanosToSeconds(fix.time_ns - t0), p.head<2>(), fix.hdop});
    }
    for (std::size_t i = 1; i < gps.size(); ++i) {
      const double span = gps[i].time_s - gps[i - 1].time_s;
      if (span > 0.0 && span < 3.0) {
        gps_speed.push_back({0.5 * (gps[i].time_s + gps[i - 1].time_s),
                             (gps[i].enu_m - gps[i - 1].enu_m).norm() / span});
      }
    }
  }
  // Stops: a quiet accelerometer and gyro, and GPS speed below 0.5 m/s where GPS exists.
  std::vector<bool> stationary = solvers::DetectStationary(t, accel_x, gyro_z, 1.0, 0.05, 0.01);
  for (std::size_t k = 0, g = 0; k < t.size() && !gps_speed.empty(); ++k) {
    while (g + 1 < gps_speed.size() && gps_speed[g + 1].time_s <= t[k]) ++g;
    if (gps_speed[g].speed_mps > 0.5) stationary[k] = false;
  }

  // 2. Yaw and gyro bias.
  solvers::YawSmootherOptions yaw_options;
  yaw_options.keyframe_stride = o.keyframe_stride;
  yaw_options.mag_sample_interval_s = dt;
  yaw_options.heading_offset_rad = -o.declination_deg * M_PI / 180.0;
  yaw_options.mag_loss = o.heading_loss;
  yaw_options.solver = o.solver;
  const auto yaw = solvers::SmoothYaw({t, gyro_z, mag_yaw}, yaw_options);
  std::ofstream yaw_out = OpenOut(o.out_dir, "yaw.csv");
  yaw_out << "time_s,yaw_enu_rad,gyro_bias_radps\n";
  for (std::size_t i = 0; i < yaw.keyframe_time_s.size(); ++i) {
    yaw_out << yaw.keyframe_time_s[i] << "," << yaw.yaw_enu_rad[i] << "," << yaw.gyro_bias_radps[i]
            << "\n";
  }
  summary << "[yaw]\n" << yaw.summary.BriefReport() << "\n";

  // 3. Forward speed and accelerometer bias.
  solvers::AccelBiasOptions speed_options;
  speed_options.keyframe_stride = o.keyframe_stride;
  speed_options.gps_loss = o.gps_loss;
  speed_options.solver = o.solver;
  const auto speed =
      solvers::EstimateSpeedAndBias({t, accel_x, stationary, gps_speed}, speed_options);
  std::ofstream speed_out = OpenOut(o.out_dir, "speed.csv");
  speed_out << "time_s,speed_mps,accel_bias_mps2\n";
  for (std::size_t i = 0; i < speed.keyframe_time_s.size(); ++i) {
    speed_out << speed.keyframe_time_s[i] << "," << speed.speed_mps[i] << ","
              << speed.BiasAt(speed.keyframe_time_s[i]) << "\n";
  }
  summary << "[speed]\n" << speed.summary.BriefReport() << "\n" << speed.message << "\n";

  // 4. Lever arm.
  std::vector<double> speed_series;
  for (double time : t) speed_series.push_back(speed.SpeedAt(time));
  solvers::LeverArmOptions lever_options;
  lever_options.sample_interval_s = dt;
  const int half_window = std::max(1, static_cast<int>(std::lround(0.2 / dt)));
  std::ofstream lever_out = OpenOut(o.out_dir, "lever_arm.txt");
  try {
    const auto lever = solvers::EstimateLeverArm(
        solvers::LeverArmSamplesFromSeries(t, gyro_z, speed_series, accel_y, half_window),
        lever_options);
    lever_out << "x_c_m " << lever.x_c_m << "\nb_y_mps2 " << lever.b_y_mps2 << "\nx_c_ci95_m "
              << lever.x_c_ci95_low_m << " " << lever.x_c_ci95_high_m << "\nsamples "
              << lever.samples_used << "\ncovariance (" << lever.covariance_message << ")\n";
    if (lever.covariance) lever_out << *lever.covariance << "\n";
    lever_out << "mean_of_ratio_m "
              << solvers::LeverArmMeanOfRatio(solvers::LeverArmSamplesFromSeries(
                                                  t, gyro_z, speed_series, accel_y, half_window),
                                              1e-3)
              << "\n";
    summary << "[lever arm]\n" << lever.summary.BriefReport() << "\n";
  } catch (const Error& error) {
    lever_out << "not estimated: " << error.what() << "\n";
  }

  // 5. Joint smoother.
  solvers::JointSmootherOptions joint_options;
  joint_options.keyframe_stride = o.keyframe_stride;
  joint_options.mag_sample_interval_s = dt;
  joint_options.heading_offset_initial_rad = yaw_options.heading_offset_rad;
  joint_options.gps_sigma_m = o.gps_sigma_m;
  joint_options.gps_loss = o.gps_loss;
  joint_options.mag_loss = o.heading_loss;
  joint_options.gps_mode = gps_mode;
  joint_options.outages = outages;
  joint_options.solver = o.solver;
  const auto joint =
      solvers::SmoothDrive({t, gyro_z, accel_x, mag_yaw, stationary, gps}, joint_options);
  std::ofstream trajectory = OpenOut(o.out_dir, "trajectory.csv");
  std::ofstream tum = OpenOut(o.out_dir, "trajectory.tum");
  trajectory << "time_s,east_m,north_m,yaw_enu_rad,speed_mps,gyro_bias_radps,accel_bias_mps2\n";
  tum << std::fixed << std::setprecision(6);
  for (std::size_t i = 0; i < joint.keyframe_time_s.size(); ++i) {
    const auto& p = joint.position_enu_m[i];
    trajectory << joint.keyframe_time_s[i] << "," << p.x() << "," << p.y() << ","
               << joint.yaw_enu_rad[i] << "," << joint.speed_mps[i] << ","
               << joint.gyro_bias_radps[i] << "," << joint.accel_bias_mps2[i] << "\n";
    // TUM: unix time, position, unit quaternion of a rotation yaw about z.
    tum << NanosToSeconds(t0) + joint.keyframe_time_s[i] << " " << p.x() << " " << p.y()
        << " 0 0 0 " << std::sin(joint.yaw_enu_rad[i] / 2) << " "
        << std::cos(joint.yaw_enu_rad[i] / 2) << "\n";
  }
  summary << "[joint]\n"
          << joint.summary.BriefReport() << "\nheading_offset_rad " << joint.heading_offset_rad
          << " gps_factors " << joint.gps_factors << "\n";
  std::cout << "magnetometer: " << solvers::MagFitTypeName(mag.fit_type) << " fit, "
            << mag.observability.message << "\nyaw: " << yaw.keyframe_time_s.size()
            << " keyframes\nspeed: " << speed.message << "\njoint: " << joint.gps_factors
            << " GPS factors, heading offset " << joint.heading_offset_rad * 180.0 / M_PI
            << " deg\nwritten to " << o.out_dir << "\n";
  return 0;
}

}  // namespace

int RunOptimise(const std::vector<std::string>& args) {
  OptimiseOptions o;
  LoadOptions load;
  std::string mounting;
  po::options_description options("Optimise");
  options.add_options()("calibration",
                        po::value<std::vector<std::string>>(&o.calibration_files)->composing(),
                        "the circles recording (files of one recording)")(
      "drive", po::value<std::vector<std::string>>(&o.drive_files)->composing(),
      "the drive (files of one recording)")("out", po::value<std::string>(&o.out_dir),
                                            "output folder")(
      "mag-fit", po::value<std::string>(&o.mag_fit)->default_value("auto"),
      "magnetometer fit: eye, diag, sym or auto")(
      "mag-noise-density", po::value<double>(&o.mag_noise_density)->default_value(1.4e-8),
      "magnetometer white-noise density [T/sqrt(Hz)]")(
      "mag-loss", po::value<std::string>(&o.mag_loss.type)->default_value("huber"),
      "loss of the magnetometer fit: none, huber, cauchy")(
      "mag-loss-scale", po::value<double>(&o.mag_loss.scale)->default_value(3.0),
      "its scale [sigmas]")("heading-loss",
                            po::value<std::string>(&o.heading_loss.type)->default_value("cauchy"),
                            "loss of the magnetic heading factors")(
      "heading-loss-scale", po::value<double>(&o.heading_loss.scale)->default_value(2.0),
      "its scale [sigmas]")("gps-loss",
                            po::value<std::string>(&o.gps_loss.type)->default_value("huber"),
                            "loss of the GPS factors")(
      "gps-loss-scale", po::value<double>(&o.gps_loss.scale)->default_value(2.0),
      "its scale [sigmas]")("declination-deg",
                            po::value<double>(&o.declination_deg)->default_value(-14.0),
                            "magnetic declination, east positive [deg] (Boston: -14)")(
      "keyframe-stride", po::value<int>(&o.keyframe_stride)->default_value(8),
      "IMU samples per keyframe interval")("gps-sigma",
                                           po::value<double>(&o.gps_sigma_m)->default_value(2.0),
                                           "GPS position sigma per axis at HDOP 1 [m]")(
      "gps-mode", po::value<std::string>(&o.gps_mode)->default_value("all"),
      "joint smoother GPS: all, outages or none")(
      "outage", po::value<std::vector<std::string>>(&o.outages)->composing(),
      "GPS outage START:END [s from the first IMU sample] (with --gps-mode outages); repeatable")(
      "linear-solver",
      po::value<std::string>(&o.solver.linear_solver)->default_value("sparse_normal_cholesky"),
      "Ceres linear solver")("threads", po::value<int>(&o.solver.threads)->default_value(1),
                             "Ceres threads")(
      "max-iterations", po::value<int>(&o.solver.max_iterations)->default_value(100),
      "Ceres iterations per problem")(
      "function-tolerance", po::value<double>(&o.solver.function_tolerance)->default_value(1e-6),
      "Ceres relative cost-change tolerance");
  options.add(LoadOptionsDescription(load, mounting));
  po::positional_options_description positional;
  po::variables_map values;
  if (!ParseCommandLine("optimise", "--calibration FILE... --drive FILE... --out DIR", args,
                        options, positional, values)) {
    return 0;
  }
  FinishLoadOptions(mounting, load);
  if (o.calibration_files.empty() || o.drive_files.empty() || o.out_dir.empty()) {
    throw Error("nav optimise needs --calibration, --drive and --out (see nav optimise --help)");
  }
  return Optimise(o, load);
}

}  // namespace nav::cli
