// nav optimise [--calibration CIRCLES...] --drive DRIVE... --out DIR: the Ceres problems of
// nav::solvers on a circles recording and a drive (docs/solvers/optimise.md); without --calibration
// step 1 runs on the drive's own samples and the joint smoother refines the calibration:
//   1. magnetometer calibration on the circles (2D, horizontal components), started from the
//      closed-form (report) calibration, both written side by side,
//   2. yaw + gyro bias (gyro and calibrated magnetometer),
//   3. forward speed + accelerometer bias segments (stops, GPS speed),
//   4. lever arm x_c (lateral accelerometer, yaw rate, the speed of 3),
//   5. the joint planar smoother (GPS, all / outages / none).
// Writes mag_calibration.txt, lever_arm.txt, yaw.csv, speed.csv, trajectory.csv,
// trajectory.tum (TUM: time x y z qx qy qz qw, ENU about the first GPS fix), joint_globals.csv
// (the joint smoother's globals with 95 % intervals), position_covariance.csv (2x2 ENU position
// covariance every 10 s), summary.txt (every Ceres summary; the GPS error model) and, with GPS
// error states, gps_error.csv (t_s, bias_east_m, bias_north_m).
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
#include "nav/io/assembly/load.h"
#include "nav/solvers/gps_error_model.h"
#include "nav/solvers/optimise_pipeline.h"
#include "optimise_options.h"

namespace nav::cli {
namespace {

using solvers::LossSettings;

struct OptimiseOptions {
  std::vector<std::string> calibration_files;
  std::vector<std::string> drive_files;
  std::string out_dir;
  solvers::OptimiseSettings settings;
};

std::ofstream OpenOut(const std::string& dir, const std::string& name) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot open for writing");
  out << std::setprecision(10);
  return out;
}

template <int kDim>
void WriteMagCalibration(std::ostream& out, const solvers::MagCalibrationResult<kDim>& r) {
  out << "fit_type " << solvers::MagFitTypeName(r.fit_type) << "\n";
  out << "hard_iron_tesla " << r.calibration.hard_iron_tesla.transpose() << "\n";
  out << "soft_iron\n" << r.calibration.soft_iron << "\n";
  out << "field_tesla " << r.calibration.field_tesla << "\n";
  out << "noise_sigma_tesla " << r.noise_sigma_tesla << "\n";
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

int Optimise(const OptimiseOptions& options, const LoadOptions& load,
             const RoleSegments& segments) {
  const solvers::OptimiseSettings& o = options.settings;
  // Option errors first, before anything is loaded or written.
  solvers::CheckOptimiseSettings(o);
  std::filesystem::create_directories(options.out_dir);
  const std::string& out_dir = options.out_dir;
  std::ofstream summary = OpenOut(out_dir, "summary.txt");
  const bool has_circles = !options.calibration_files.empty();
  const Drive circles =
      has_circles ? LoadDrive(options.calibration_files, WithSegment(load, segments.calibration))
                  : Drive();
  const Drive drive = LoadDrive(options.drive_files, WithSegment(load, segments.drive));
  if (has_circles) PrintWarnings("calibration log", circles.metadata.warnings);
  PrintWarnings("drive log", drive.metadata.warnings);
  RequireDriveImu(drive, options.drive_files, "optimise",
                  "at least 2 (the Ceres problems integrate the drive's IMU)");
  const solvers::OptimiseResult r = has_circles ? solvers::RunOptimisePipeline(circles, drive, o)
                                                : solvers::RunOptimisePipeline(drive, o);
  for (const Warning& w : r.warnings)
    std::cerr << "warning " << w.code << ": " << w.message << "\n";

  // 1. Magnetometer calibration, with the closed-form initial guess side by side.
  const auto& mag = r.mag;
  const auto& closed = r.closed_form_mag;
  const auto& circle_xy = r.circle_xy_tesla;
  std::ofstream mag_out = OpenOut(out_dir, "mag_calibration.txt");
  if (r.mag_from_drive) {
    // No circles: the fit below ran on the drive's own samples ("circles" = the drive), and the
    // calibration written is the joint smoother's refinement of it.
    const auto& fit = r.mag_drive_fit;
    mag_out << "calibrated_from drive (no circles recording; refined in the joint smoother)\n"
            << "drive_fit hard_iron_tesla " << fit.hard_iron_tesla.transpose() << " soft_iron "
            << fit.soft_iron(0, 0) << " " << fit.soft_iron(0, 1) << " " << fit.soft_iron(1, 1)
            << "\njoint_observability " << r.joint.mag_observability.message << "\n";
  }
  WriteMagCalibration(mag_out, mag);
  // Side by side: the spread of the calibrated radius (std / mean over the circles; 0 for a
  // perfect calibration) of the closed-form map and of the optimised one.
  auto radius_spread = [&](auto correct) {
    double sum = 0.0, sum_sq = 0.0;
    for (const auto& m : circle_xy) {
      const double radius = correct(m);
      sum += radius, sum_sq += radius * radius;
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

  // 2. Yaw and gyro bias.
  const auto& yaw = r.yaw;
  std::ofstream yaw_out = OpenOut(out_dir, "yaw.csv");
  yaw_out << "time_s,yaw_enu_rad,gyro_bias_radps\n";
  for (std::size_t i = 0; i < yaw.keyframe_time_s.size(); ++i) {
    yaw_out << yaw.keyframe_time_s[i] << "," << yaw.yaw_enu_rad[i] << "," << yaw.gyro_bias_radps[i]
            << "\n";
  }
  summary << "[yaw]\n" << yaw.summary.BriefReport() << "\n";

  // 3. Forward speed and accelerometer bias.
  const auto& speed = r.speed;
  std::ofstream speed_out = OpenOut(out_dir, "speed.csv");
  // road_gravity_mps2: the road-pitch state p = g sin(grade), empty when not modelled.
  speed_out << "time_s,speed_mps,accel_bias_mps2,road_gravity_mps2\n";
  for (std::size_t i = 0; i < speed.keyframe_time_s.size(); ++i) {
    speed_out << speed.keyframe_time_s[i] << "," << speed.speed_mps[i] << ","
              << speed.BiasAt(speed.keyframe_time_s[i]) << ",";
    if (i < speed.road_gravity_mps2.size()) speed_out << speed.road_gravity_mps2[i];
    speed_out << "\n";
  }
  summary << "[speed]\n" << speed.summary.BriefReport() << "\n" << speed.message << "\n";

  // 4. Lever arm.
  std::ofstream lever_out = OpenOut(out_dir, "lever_arm.txt");
  if (r.lever) {
    const auto& lever = *r.lever;
    lever_out << "x_c_m " << lever.x_c_m << "\nb_y_mps2 " << lever.b_y_mps2 << "\nx_c_ci95_m "
              << lever.x_c_ci95_low_m << " " << lever.x_c_ci95_high_m << "\nsamples "
              << lever.samples_used << "\nkappa " << lever.kappa << " sigma " << lever.kappa_sigma
              << "\nx_c_sigma_inflation " << lever.x_c_sigma_inflation << "\nnoise_sigma_mps2 "
              << lever.noise_sigma_mps2 << "\ncovariance (" << lever.covariance_message << ")\n";
    if (lever.covariance) lever_out << *lever.covariance << "\n";
    lever_out << "mean_of_ratio_m " << r.lever_mean_of_ratio_m << "\n";
    summary << "[lever arm]\n" << lever.summary.BriefReport() << "\n";
  } else {
    lever_out << "not estimated: " << r.lever_message << "\n";
  }

  // 5. Joint smoother.
  const auto& joint = r.joint;
  const TimeNs t0 = r.t0_ns;
  std::ofstream trajectory = OpenOut(out_dir, "trajectory.csv");
  std::ofstream tum = OpenOut(out_dir, "trajectory.tum");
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
  // name, unit, value, sigma, 95 % interval, estimated (0: held at its initial value)
  std::ofstream globals_out = OpenOut(out_dir, "joint_globals.csv");
  globals_out << "name,unit,value,sigma,ci95_low,ci95_high,estimated\n" << std::setprecision(9);
  for (const auto& g : joint.globals) {
    globals_out << g.name << "," << g.unit << "," << g.value << "," << g.sigma << "," << g.ci95_low
                << "," << g.ci95_high << "," << (g.estimated ? 1 : 0) << "\n";
  }
  // time [s], covariance of (east, north) [m^2]: ee, en, nn
  std::ofstream covariance_out = OpenOut(out_dir, "position_covariance.csv");
  covariance_out << "time_s,cov_ee_m2,cov_en_m2,cov_nn_m2\n" << std::setprecision(9);
  for (std::size_t j = 0; j < joint.position_covariance_m2.size(); ++j) {
    const auto& c = joint.position_covariance_m2[j];
    covariance_out << joint.keyframe_time_s[joint.covariance_keyframes[j]] << "," << c(0, 0) << ","
                   << c(0, 1) << "," << c(1, 1) << "\n";
  }
  summary << "[joint]\n"
          << joint.summary.BriefReport() << "\nheading_offset_rad " << joint.heading_offset_rad
          << " gps_factors " << joint.gps_factors << "\n";
  if (!joint.covariance_message.empty()) {
    summary << joint.covariance_message << "\n";
    std::cerr << "warning: " << joint.covariance_message << "\n";
  }
  const std::string gps_model = r.gps_error_model.Describe();
  summary << "[gps error model]\n" << gps_model << "\n";
  if (!joint.gps_bias_enu_m.empty()) {
    std::ofstream gps_error_out = OpenOut(out_dir, "gps_error.csv");
    solvers::WriteGpsErrorStates(joint, gps_error_out);
  }
  std::cout << "magnetometer: "
            << (r.mag_from_drive ? "calibrated from the drive alone (no circles recording), " : "")
            << solvers::MagFitTypeName(mag.fit_type) << " fit, " << mag.observability.message
            << (r.mag_from_drive
                    ? "; refined in the joint smoother: " + r.joint.mag_observability.message
                    : std::string())
            << "\nyaw: " << yaw.keyframe_time_s.size() << " keyframes\nspeed: " << speed.message
            << "\njoint: " << joint.gps_factors << " GPS factors, heading offset "
            << joint.heading_offset_rad * 180.0 / M_PI << " deg\n"
            << gps_model << "\nwritten to " << out_dir << "\n";
  return 0;
}

}  // namespace

namespace {

// An option whose default is the field's current value (OptimiseSettings' defaults: one
// definition, the function tolerance below excepted); doubles print as written ("0.2", not
// "0.20000000000000001").
template <typename T>
po::typed_value<T>* Default(T* target) {
  return po::value<T>(target)->default_value(*target);
}
template <>
po::typed_value<double>* Default(double* target) {
  return DoubleValue(target, *target);
}

}  // namespace

po::options_description OptimiseSettingsDescription(solvers::OptimiseSettings& s) {
  po::options_description options("Ceres problems");
  options.add_options()("mag-fit", Default(&s.mag_fit), "magnetometer fit: eye, diag, sym or auto")(
      "mag-noise-density", Default(&s.mag_noise_density),
      "magnetometer white-noise density [T/sqrt(Hz)]")(
      "mag-loss", Default(&s.mag_loss.type), "loss of the magnetometer fit: none, huber, cauchy")(
      "mag-loss-scale", Default(&s.mag_loss.scale), "its scale [sigmas]")(
      "heading-loss", Default(&s.heading_loss.type), "loss of the magnetic heading factors")(
      "heading-loss-scale", Default(&s.heading_loss.scale), "its scale [sigmas]")(
      "gps-loss", Default(&s.gps_loss.type), "loss of the GPS factors")(
      "gps-loss-scale", Default(&s.gps_loss.scale), "its scale [sigmas]")(
      "declination-deg", Default(&s.declination_deg),
      "magnetic declination, east positive [deg] (Boston: -14); the joint smoother refines it")(
      "keyframe-stride", Default(&s.keyframe_stride), "IMU samples per keyframe interval")(
      "max-keyframe-interval", Default(&s.max_keyframe_interval_s),
      "longest keyframe interval [s]: the stride is lowered on low-rate logs")(
      "rate-aware-noise", Default(&s.rate_aware_noise),
      "raise the IMU noise densities to the sampling's discretisation error [bool]")(
      "motion-noise", Default(&s.joint_densities.motion_m_per_sqrt_s),
      "joint smoother motion-model density [m/sqrt(s)] (0: the default)")(
      "gyro-noise", Default(&s.joint_densities.gyro_radps_per_sqrt_hz),
      "joint smoother gyro noise density [rad/s/sqrt(Hz)] (0: the default, raised on "
      "low-rate logs)")("gyro-bias-walk",
                        Default(&s.joint_densities.gyro_bias_walk_radps2_per_sqrt_hz),
                        "joint smoother gyro bias random walk [rad/s^2/sqrt(Hz)] (0: the default)")(
      "accel-noise", Default(&s.joint_densities.accel_mps2_per_sqrt_hz),
      "joint smoother forward accelerometer density [m/s^2/sqrt(Hz)] (0: from the data)")(
      "lateral-accel-noise", Default(&s.joint_densities.lateral_accel_mps2_per_sqrt_hz),
      "joint smoother lateral accelerometer density [m/s^2/sqrt(Hz)] (0: from the data)")(
      "accel-bias-walk", Default(&s.joint_densities.accel_bias_walk_mps3_per_sqrt_hz),
      "joint smoother accelerometer bias random walk [m/s^3/sqrt(Hz)] (0: the default)")(
      "mag-heading-noise", Default(&s.joint_densities.mag_heading_rad_per_sqrt_hz),
      "joint smoother magnetic heading density [rad/sqrt(Hz)] (0: the default)")(
      "mag-reweight", Default(&s.mag_reweight),
      "re-weight the magnetic heading by its scatter against the GPS-aided heading [bool]")(
      "mag-reweight-threshold", Default(&s.mag_reweight_threshold),
      "whitened RMS of the magnetic heading residuals above which it is re-weighted")(
      "mag-reweight-passes", Default(&s.mag_reweight_passes),
      "most joint-smoother re-solves of the re-weighting")(
      "mag-reweight-correlation", Default(&s.mag_reweight_correlation),
      "inflate the re-weighted sigma for the residuals' lag-one correlation [bool]")(
      "gps-sigma", Default(&s.gps_sigma_m),
      "GPS position sigma per axis at HDOP 1 [m] (with GPS error states: the white part)")(
      "gps-bias-sigma", Default(&s.gps_bias_sigma_m),
      "joint smoother GPS error states: stationary sigma per axis of a Gauss-Markov GPS error "
      "per fix [m] (0: off, fixes independent)")("gps-bias-tau", Default(&s.gps_bias_tau_s),
                                                 "correlation time of that GPS error [s]")(
      "gps-error-model", Default(&s.gps_error_model),
      "joint smoother GPS error model: white (independent fixes), gauss-markov (error states "
      "with --gps-bias-sigma / --gps-bias-tau) or auto (found from the data: the white sigma, "
      "whether the error is time-correlated, its sigma and correlation time); --gps-bias-sigma > "
      "0 means gauss-markov whatever this says")(
      "lever-arm-window", Default(&s.lever_arm_window_s),
      "half window of the omegadot central difference for x_c [s]")(
      "gps-mode", Default(&s.gps_mode), "joint smoother GPS: all, outages or none")(
      "outage", po::value<std::vector<std::string>>(&s.outages)->composing(),
      "GPS outage START:END [s from the first IMU sample] (with --gps-mode outages); repeatable")(
      "linear-solver", Default(&s.solver.linear_solver), "Ceres linear solver")(
      "trust-region", Default(&s.solver.trust_region),
      "Ceres trust-region strategy: levenberg_marquardt or dogleg")(
      "threads", Default(&s.solver.threads), "covariance threads (solves use one: same results)")(
      "max-iterations", Default(&s.solver.max_iterations), "Ceres iterations per problem")(
      // Looser than SolverSettings' 1e-10: these problems converge to their noise long before.
      "function-tolerance",
      po::value<double>(&s.solver.function_tolerance)->default_value(1e-6, "1e-6"),
      "Ceres relative cost-change tolerance")(
      "speed-gps-sigma", Default(&s.speed_gps_sigma_mps),
      "speed + bias problem: sigma of the GPS speed from differenced fixes [m/s] (of the first "
      "solve when re-estimated)")(
      "speed-gps-sigma-estimate", Default(&s.speed_gps_sigma_estimate),
      "speed + bias problem: re-estimate that sigma from the GPS-speed residuals (1.4826 times "
      "their median absolute value) and solve again [bool]")(
      "speed-roll-from-lateral", Default(&s.speed_roll_from_lateral_accel),
      "speed + bias problem: the case roll of the road-pitch process from the lateral "
      "accelerometer (else one constant per drive) [bool]");
  return options;
}

int RunOptimise(const std::vector<std::string>& args) {
  OptimiseOptions o;
  LoadOptions load;
  RoleSegments segments;
  std::string mounting;
  po::options_description options("Optimise");
  options.add_options()("calibration",
                        po::value<std::vector<std::string>>(&o.calibration_files)->composing(),
                        "the circles recording (files of one recording); without it the "
                        "magnetometer is calibrated from the drive alone")(
      "drive", po::value<std::vector<std::string>>(&o.drive_files)->composing(),
      "the drive (files of one recording)")("out", po::value<std::string>(&o.out_dir),
                                            "output folder");
  options.add(OptimiseSettingsDescription(o.settings));
  options.add(LoadOptionsDescription(load, mounting)).add(RoleSegmentsDescription(segments));
  po::positional_options_description positional;
  po::variables_map values;
  if (!ParseCommandLine("optimise", "[--calibration FILE...] --drive FILE... --out DIR", args,
                        options, positional, values)) {
    return 0;
  }
  FinishLoadOptions(mounting, load);
  if (o.drive_files.empty() || o.out_dir.empty()) {
    throw Error("nav optimise needs --drive and --out (see nav optimise --help)");
  }
  return Optimise(o, load, segments);
}

}  // namespace nav::cli
