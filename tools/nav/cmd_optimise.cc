// nav optimise [--calibration CIRCLES...] --drive DRIVE... --out DIR: the Ceres problems of
// nav::solvers on a circles recording and a drive (docs/solvers/optimise.md); without --calibration
// step 1 runs on the drive's own samples and the joint smoother refines the calibration:
//   1. magnetometer calibration on the circles (2D, horizontal components), started from the
//      closed-form (report) calibration, both written side by side,
//   2. yaw + gyro bias (gyro and calibrated magnetometer),
//   3. forward speed + accelerometer bias segments (stops, GPS speed),
//   4. lever arm x_c (lateral accelerometer, yaw rate, the speed of 3),
//   5. the joint planar smoother (GPS, all / outages / none).
// Writes the files of optimised_files.h (mag_calibration.csv, lever_arm.csv, joint_globals.csv,
// yaw_smoother.csv, speed.csv, trajectory.csv, trajectory.tum, position_covariance.csv and, with
// GPS error states, gps_error.csv; docs/formats/outputs.md) and summary.txt (every Ceres summary,
// the magnetometer fit's candidates and covariance, the closed-form calibration beside it, the
// GPS error model).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "command.h"
#include "command_api.h"
#include "nav/closed_form/magnetometer.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/load.h"
#include "nav/output/table_writer.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "optimise_options.h"
#include "optimised_files.h"
#include "run_pipeline.h"

namespace nav::cli {
namespace {

using solvers::LossSettings;

std::ofstream OpenOut(const std::string& dir, const std::string& name) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot open for writing");
  out << std::setprecision(10);
  return out;
}

// The fit's details beyond mag_calibration.csv, for summary.txt.
template <int kDim>
void DescribeMagFit(std::ostream& out, const solvers::MagCalibrationResult<kDim>& r) {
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

}  // namespace

pipeline::OptimiseResult SolveOptimise(const OptimiseCommand& command, std::ostream& log) {
  const RecordingInputs& in = command.inputs;
  const pipeline::OptimiseSettings& o = command.settings;
  // Option errors first, before anything is loaded.
  pipeline::CheckOptimiseSettings(o);
  if (in.drive_logs.empty()) throw Error("nav optimise needs --drive (see nav optimise --help)");
  const Recordings recordings = LoadRecordings(
      in, "optimise", "at least 2 (the Ceres problems integrate the drive's IMU)", log);
  const Drive& drive = recordings.drive;
  return recordings.has_circles ? pipeline::RunOptimisePipeline(recordings.circles, drive, o)
         : !in.calibration_file.empty()
             ? RunWithCalibrationFile(ReadCalibrationFile(in.calibration_file), drive, o)
             : pipeline::RunOptimisePipeline(drive, o);
}

void WriteOptimiseFiles(const std::string& out_dir, const pipeline::OptimiseResult& r,
                        std::ostream& log) {
  std::filesystem::create_directories(out_dir);
  std::ofstream summary = OpenOut(out_dir, "summary.txt");
  for (const Warning& w : r.warnings)
    std::cerr << "warning " << w.code << ": " << w.message << "\n";

  // 1. Magnetometer calibration, with the closed-form initial guess side by side.
  const auto& mag = r.mag;
  const auto& closed = r.closed_form_mag;
  const auto& circle_xy = r.circle_xy_tesla;
  std::ostream& mag_out = summary;
  mag_out << "[magnetometer calibration]\n";
  if (r.mag_from_drive) {
    // No circles: the fit below ran on the drive's own samples ("circles" = the drive), and the
    // calibration written is the joint smoother's refinement of it.
    const auto& fit = r.mag_drive_fit;
    mag_out << "calibrated_from drive (no circles recording; refined in the joint smoother)\n"
            << "drive_fit hard_iron_tesla " << fit.hard_iron_tesla.transpose() << " soft_iron "
            << fit.soft_iron(0, 0) << " " << fit.soft_iron(0, 1) << " " << fit.soft_iron(1, 1)
            << "\njoint_observability " << r.joint.mag_observability.message << "\n";
  }
  DescribeMagFit(mag_out, mag);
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
  summary << "[yaw]\n" << yaw.summary.BriefReport() << "\n";

  // 3. Forward speed and accelerometer bias.
  const auto& speed = r.speed;
  summary << "[speed]\n" << speed.summary.BriefReport() << "\n" << speed.message << "\n";

  // 4. Lever arm.
  if (r.lever) {
    const auto& lever = *r.lever;
    summary << "[lever arm]\n"
            << lever.summary.BriefReport() << "\ncovariance of (x_c, b_y) ("
            << lever.covariance_message << ")\n";
    if (lever.covariance) summary << *lever.covariance << "\n";
  } else {
    summary << "[lever arm]\nnot estimated: " << r.lever_message << "\n";
  }

  // 5. Joint smoother.
  const auto& joint = r.joint;
  summary << "[joint]\n"
          << joint.summary.BriefReport() << "\nheading_offset_rad "
          << joint.Global(solvers::JointGlobal::kHeadingOffset) << " gps_factors "
          << joint.gps_factors << "\n";
  if (!joint.covariance_message.empty()) {
    summary << joint.covariance_message << "\n";
    std::cerr << "warning: " << joint.covariance_message << "\n";
  }
  const std::string gps_model = r.gps_error_model.Describe();
  summary << "[gps error model]\n" << gps_model << "\n";
  const std::string bias_walk = r.gyro_bias_walk.Describe();
  summary << "[gyro bias walk]\n" << bias_walk << "\n";
  WriteOptimisedFiles(out_dir, r, r.mag_from_drive ? "drive" : "circles");
  log << "magnetometer: "
      << (r.mag_from_drive ? "calibrated from the drive alone (no circles recording), " : "")
      << solvers::MagFitTypeName(mag.fit_type) << " fit, " << mag.observability.message
      << (r.mag_from_drive ? "; refined in the joint smoother: " + r.joint.mag_observability.message
                           : std::string())
      << "\nyaw: " << yaw.keyframe_time_s.size() << " keyframes\nspeed: " << speed.message
      << "\njoint: " << joint.gps_factors << " GPS factors, heading offset "
      << joint.Global(solvers::JointGlobal::kHeadingOffset) * 180.0 / M_PI << " deg\n"
      << gps_model << "\n"
      << bias_walk << "\nstage timings: " << pipeline::DescribeStageTimings(r) << "\nwritten to "
      << out_dir << "\n";
}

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

po::options_description OptimiseSettingsDescription(pipeline::OptimiseSettings& s) {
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
                        "gyro bias random walk of the joint and yaw smoothers [rad/s^2/sqrt(Hz)] "
                        "(0: learned by the evidence with GPS, else the default)")(
      "gyro-bias-walk-learn", Default(&s.gyro_bias_walk.learn),
      "learn the gyro bias walk by the evidence of the GPS-aided joint solve [bool]")(
      "accel-noise", Default(&s.joint_densities.accel_mps2_per_sqrt_hz),
      "joint smoother forward accelerometer density [m/s^2/sqrt(Hz)] (0: from the data)")(
      "lateral-accel-noise", Default(&s.joint_densities.lateral_accel_mps2_per_sqrt_hz),
      "joint smoother lateral accelerometer density [m/s^2/sqrt(Hz)] (0: from the data)")(
      "accel-bias-walk", Default(&s.joint_densities.accel_bias_walk_mps3_per_sqrt_hz),
      "joint smoother accelerometer bias random walk [m/s^3/sqrt(Hz)] (0: the default)")(
      "mag-heading-noise", Default(&s.joint_densities.mag_heading_rad_per_sqrt_hz),
      "joint smoother magnetic heading density [rad/sqrt(Hz)] (0: the default)")(
      "mag-error-model", Default(&s.mag_error_model),
      "magnetometer heading error model: auto (white noise + a Gauss-Markov disturbance whose "
      "sigma and correlation time come from the data, when that sigma is above "
      "--mag-error-min-ratio times the white factors' sigma), reweight (the inflation of "
      "every factor's sigma by the "
      "residuals' scatter) or white (neither)")(
      "mag-error-passes", Default(&s.mag_error_passes),
      "most joint-smoother solves with the magnetometer error model (auto)")(
      "mag-error-min-ratio", Default(&s.mag_error_min_ratio),
      "learned disturbance sigma above which the model is used, in units of the white factor "
      "sigma (auto)")("gyro-scale", Default(&s.estimate_gyro_scale),
                      "estimate the gyro z scale factor in the joint smoother (with GPS) [bool]")(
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

bool ParseOptimiseCommand(const std::vector<std::string>& args, OptimiseCommand* command) {
  RecordingInputs& in = command->inputs;
  std::string mounting;
  po::options_description options("Optimise");
  options.add_options()("calibration",
                        po::value<std::vector<std::string>>(&in.calibration_logs)->composing(),
                        "the circles recording (files of one recording); without it the "
                        "magnetometer is calibrated from the drive alone")(
      "calibration-file", po::value<std::string>(&in.calibration_file),
      "calibration.cfg of an earlier nav run (another drive of the car): its magnetometer "
      "calibration and learned constants instead of --calibration")(
      "drive", po::value<std::vector<std::string>>(&in.drive_logs)->composing(),
      "the drive (files of one recording)")("out", po::value<std::string>(&in.out_dir),
                                            "output folder");
  options.add(OptimiseSettingsDescription(command->settings));
  options.add(LoadOptionsDescription(in.load, mounting)).add(RoleSegmentsDescription(in.segments));
  po::positional_options_description positional;
  po::variables_map values;
  if (!ParseCommandLine(
          "optimise", "[--calibration FILE... | --calibration-file FILE] --drive FILE... --out DIR",
          args, options, positional, values)) {
    return false;
  }
  FinishLoadOptions(mounting, in.load);
  RequireOneCalibrationSource(in.calibration_logs, in.calibration_file);
  return true;
}

int RunOptimise(const std::vector<std::string>& args) {
  OptimiseCommand command;
  if (!ParseOptimiseCommand(args, &command)) return 0;
  const RecordingInputs& in = command.inputs;
  if (in.drive_logs.empty() || in.out_dir.empty()) {
    throw Error("nav optimise needs --drive and --out (see nav optimise --help)");
  }
  pipeline::CheckOptimiseSettings(command.settings);
  std::filesystem::create_directories(in.out_dir);  // a bad folder fails before the solves
  WriteOptimiseFiles(in.out_dir, SolveOptimise(command, std::cout), std::cout);
  return 0;
}

}  // namespace nav::cli
