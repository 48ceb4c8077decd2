#include "nav/pipeline/optimise_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <string>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/strings.h"
#include "nav/geo/geodesy.h"
#include "nav/pipeline/learned_constants.h"
#include "nav/pipeline/mag_heading_steps.h"
#include "nav/signal/signal.h"

namespace nav::pipeline {

solvers::TimeWindow ParseOutageWindow(const std::string& text) {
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

solvers::GpsMode ParseGpsMode(const std::string& name) {
  if (name == "all") return solvers::GpsMode::kAll;
  if (name == "outages") return solvers::GpsMode::kOutages;
  if (name == "none") return solvers::GpsMode::kNone;
  throw Error("unknown --gps-mode '" + name + "': expected all, outages or none");
}

int KeyframeStride(const OptimiseSettings& o, double dt_s) {
  const double fit = std::floor(o.max_keyframe_interval_s / dt_s + 1e-9);
  return std::max(1, std::min(o.keyframe_stride, static_cast<int>(std::min(fit, 1e6))));
}

double RateAwareDensity(double sensor_density, const std::vector<double>& x, double dt_s) {
  std::vector<double> dx;
  for (std::size_t k = 1; k < x.size(); ++k) {
    if (std::isfinite(x[k]) && std::isfinite(x[k - 1])) dx.push_back(x[k] - x[k - 1]);
  }
  if (dx.empty()) return sensor_density;
  return std::max(sensor_density, signal::Rms(dx) * std::sqrt(dt_s) / 2.0);
}

double WindowMeanDensity(const std::vector<double>& x, double dt_s, int stride) {
  const auto n = static_cast<std::size_t>(std::max(stride, 1));
  std::vector<double> mean;  // m_i, NaN for a window with a NaN sample
  for (std::size_t start = 0; start + n <= x.size(); start += n) {
    double sum = 0.0;
    for (std::size_t k = start; k < start + n; ++k) sum += x[k];
    mean.push_back(sum / static_cast<double>(n));
  }
  std::vector<double> d;
  for (std::size_t i = 1; i + 1 < mean.size(); ++i) {
    const double second = mean[i + 1] - 2.0 * mean[i] + mean[i - 1];
    if (std::isfinite(second)) d.push_back(second);
  }
  if (d.empty()) return std::numeric_limits<double>::quiet_NaN();
  return signal::Rms(d) / std::sqrt(6.0) * std::sqrt(static_cast<double>(n) * dt_s);
}

solvers::GpsErrorModelSettings GpsErrorSettings(const OptimiseSettings& o) {
  solvers::GpsErrorModelSettings s;
  // Error states given explicitly (gps_bias_sigma_m > 0) are the model, whatever the name.
  s.model = solvers::ParseGpsErrorModel(o.gps_error_model);
  if (o.gps_bias_sigma_m > 0.0) s.model = solvers::GpsErrorModel::kGaussMarkov;
  s.bias_sigma_m = o.gps_bias_sigma_m;
  s.bias_tau_s = o.gps_bias_tau_s;
  return s;
}

void CheckOptimiseSettings(const OptimiseSettings& o) {
  if (!(o.max_keyframe_interval_s > 0.0)) {
    throw Error("max keyframe interval must be positive (seconds)");
  }
  if (o.mag_error_model != "auto" && o.mag_error_model != "reweight" &&
      o.mag_error_model != "white") {
    throw Error("unknown --mag-error-model '" + o.mag_error_model +
                "': expected auto, reweight or white");
  }
  if (o.mag_error_passes < 1 || !(o.mag_error_min_ratio > 0.0)) {
    throw Error("--mag-error-passes must be at least 1 and the minimum ratio positive");
  }
  if (!(o.mag_reweight_threshold > 0.0) || o.mag_reweight_passes < 0) {
    throw Error(
        "magnetometer re-weighting: the threshold must be positive (whitened RMS) and the passes "
        "at least 0");
  }
  if (!(o.gps_bias_sigma_m >= 0.0) || (o.gps_bias_sigma_m > 0.0 && !(o.gps_bias_tau_s > 0.0))) {
    throw Error(
        "GPS error states: the bias sigma must be 0 (off) or positive (metres), and then the "
        "correlation time positive (seconds)");
  }
  CheckGpsErrorModelSettings(GpsErrorSettings(o));
  const OptimiseSettings::JointDensities& d = o.joint_densities;
  for (const double q :
       {d.motion_m_per_sqrt_s, d.gyro_radps_per_sqrt_hz, d.gyro_bias_walk_radps2_per_sqrt_hz,
        d.accel_mps2_per_sqrt_hz, d.lateral_accel_mps2_per_sqrt_hz,
        d.accel_bias_walk_mps3_per_sqrt_hz, d.mag_heading_rad_per_sqrt_hz}) {
    if (!(q >= 0.0)) {
      throw Error(
          "joint smoother noise densities must be positive (0: the default / from the data)");
    }
  }
  ParseGpsMode(o.gps_mode);
  for (const auto& text : o.outages) ParseOutageWindow(text);
  solvers::ParseMagFitType(o.mag_fit);
  MakeSolverOptions(o.solver);
}

namespace {

constexpr double kGravityMps2 = 9.80665;  // standard gravity [m/s^2]

// 1. Magnetometer calibration on the circles, started from the closed-form calibration (with the
// true-angle rule and rotate-back).
void CalibrateMagnetometer(const Drive& circles, const OptimiseSettings& o, OptimiseResult* r) {
  for (const auto& s : circles.imu.samples) {
    if (s.has_mag()) r->circle_xy_tesla.push_back(s.mag_tesla.head<2>());
  }
  solvers::MagCalibrationOptions mag_options;
  mag_options.fit_type = solvers::ParseMagFitType(o.mag_fit);
  mag_options.noise_density_tesla_per_sqrt_hz = o.mag_noise_density;
  mag_options.sample_interval_s = 1.0 / std::max(circles.metadata.imu.rate_hz, 1e-3);
  mag_options.loss = o.mag_loss;
  mag_options.solver = o.solver;
  mag_options.solver.linear_solver = "dense_normal_cholesky";
  std::vector<double> circle_x, circle_y;
  for (const auto& m : r->circle_xy_tesla) circle_x.push_back(m.x()), circle_y.push_back(m.y());
  const closed_form::SoftIronOptions closed_options{closed_form::SoftIronAngleRule::kAtan2, true};
  r->closed_form_mag =
      closed_form::CalibrateMagnetometer(circle_x, circle_y, closed_options).calibration;
  r->mag = solvers::FitMagEllipse(
      r->circle_xy_tesla, mag_options,
      solvers::InitialFromClosedForm(r->closed_form_mag, r->circle_xy_tesla));
}

// Flags of runs of true shortened by margin_s at both ends, except at the recording's own start
// and end (runs shorter than 2 margin_s vanish).
std::vector<bool> ShrinkRuns(const std::vector<double>& t_s, const std::vector<bool>& flags,
                             double margin_s) {
  std::vector<bool> out(flags.size(), false);
  for (std::size_t begin = 0; begin < flags.size();) {
    if (!flags[begin]) {
      ++begin;
      continue;
    }
    std::size_t end = begin;
    while (end < flags.size() && flags[end]) ++end;
    for (std::size_t k = begin; k < end; ++k) {
      // A run touching the start or the end of the recording has no departure there.
      out[k] = (begin == 0 || t_s[k] - t_s[begin] >= margin_s) &&
               (end == flags.size() || t_s[end - 1] - t_s[k] >= margin_s);
    }
    begin = end;
  }
  return out;
}

// The drive as plain series; GPS in ENU about its first fix, GPS speed between consecutive fixes.
// gps_free (gps_mode none): the fixes are kept (a caller judges against them), but the stops
// are found without their speed.
void ExtractSeries(const Drive& drive, bool gps_free, OptimiseResult* r) {
  const auto& imu = drive.imu.samples;
  r->t0_ns = imu.front().time_ns;
  r->imu_dt_s = 1.0 / std::max(drive.metadata.imu.rate_hz, 1e-3);
  for (const auto& s : imu) {
    r->t_s.push_back(NanosToSeconds(s.time_ns - r->t0_ns));
    r->gyro_z_radps.push_back(s.gyro_radps.z());
    r->gyro_y_radps.push_back(s.gyro_radps.y());
    r->accel_x_mps2.push_back(s.accel_mps2.x());
    r->accel_y_mps2.push_back(s.accel_mps2.y());
    r->gyro_x_radps.push_back(s.gyro_radps.x());
    r->mag_xy_tesla.push_back(s.has_mag() ? Eigen::Vector2d(s.mag_tesla.head<2>())
                                          : Eigen::Vector2d::Constant(kNaN));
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
    std::vector<double> fix_time_s;
    std::vector<Eigen::Vector2d> fix_enu_m;
    for (const solvers::PlanarGpsFix& fix : r->gps) {
      fix_time_s.push_back(fix.time_s);
      fix_enu_m.push_back(fix.enu_m);
    }
    // Spans under 3 s; a fix 5 m off the line of its neighbours is an outlier.
    r->gps_speed = solvers::SpeedsFromFixes(fix_time_s, fix_enu_m, 3.0, 5.0);
  }
  // Stops: a quiet accelerometer and gyro, and the GPS speed of the fixes either side below 2 m/s
  // where GPS exists; then every window is shrunk by 1 s at both ends. The speed from differenced
  // fixes of a parked car is not small (0.5 m of white noise per axis gives |dp| / dt of about
  // 0.9 m/s), so a tight threshold rejects real stops; a smooth departure (constant acceleration,
  // no turning) looks quiet, hence the GPS check on both sides and the shrinking.
  // The GPS speeds go through a median of 3 first (one outlier fix makes two speed spikes).
  r->stationary =
      solvers::DetectStationary(r->t_s, r->accel_x_mps2, r->gyro_z_radps, 1.0, 0.05, 0.01);
  std::vector<double> gps_speed;
  for (const solvers::SpeedFix& fix : r->gps_speed) gps_speed.push_back(fix.speed_mps);
  gps_speed = signal::MedianOf3(gps_speed);
  for (std::size_t k = 0, g = 0; k < r->t_s.size() && !gps_speed.empty() && !gps_free; ++k) {
    while (g + 1 < gps_speed.size() && r->gps_speed[g + 1].time_s <= r->t_s[k]) ++g;
    const double next = g + 1 < gps_speed.size() ? gps_speed[g + 1] : 0.0;
    if (std::max(gps_speed[g], next) > 2.0) r->stationary[k] = false;
  }
  r->stationary = ShrinkRuns(r->t_s, r->stationary, 1.0);
}

// 4. Lever arm from the lateral accelerometer, the yaw rate and a speed of 3 (`speed`: one solved
// without the lateral accelerometer, see Run).
void EstimateLever(const OptimiseSettings& o, const solvers::AccelBiasResult& speed,
                   OptimiseResult* r) {
  std::vector<double> speed_mps;
  for (double time : r->t_s) speed_mps.push_back(speed.SpeedAt(time));
  solvers::LeverArmOptions lever_options;
  lever_options.sample_interval_s = r->imu_dt_s;
  const int half_window =
      std::max(1, static_cast<int>(std::lround(o.lever_arm_window_s / r->imu_dt_s)));
  r->lever_samples = solvers::LeverArmSamplesFromSeries(
      r->t_s, r->gyro_z_radps, speed_mps, r->accel_y_mps2, r->accel_x_mps2, half_window);
  // Road bank from the roll gyro where the IMU rate resolves the road's tilt
  // (docs/solvers/optimise.md). The roll gyro also reads the yaw rate times the grade: the speed
  // problem's g sin(grade).
  if (r->tilt_modelled) {
    std::vector<double> road_gravity;  // NaN where the speed problem has none
    for (double time : r->t_s) {
      road_gravity.push_back(
          speed.road_gravity_mps2.empty()
              ? kNaN
              : signal::InterpolateOne(speed.keyframe_time_s, speed.road_gravity_mps2, time));
    }
    AddRoadTiltRegressors(r->t_s, r->gyro_x_radps, r->gyro_z_radps, road_gravity, half_window, 30.0,
                          kGravityMps2, &r->lever_samples);
  }
  const auto& samples = r->lever_samples;
  r->lever.reset();  // a refit (Run) replaces the first fit, also when it fails
  r->lever_message.clear();
  try {
    r->lever = solvers::EstimateLeverArm(samples, lever_options);
    r->lever_mean_of_ratio_m = solvers::LeverArmMeanOfRatio(samples, 1e-3);
    // Errors in variables: the speed's posterior covariance through x_c's sensitivity to it.
    if (r->lever->covariance && speed.speed_posterior) {
      const Eigen::MatrixXd sensitivity =
          LeverArmSpeedSensitivity(r->t_s, r->gyro_z_radps, half_window, *r->lever);
      AddSpeedCovariance(speed.SpeedCovarianceAlong(r->t_s, sensitivity), &*r->lever);
    }
  } catch (const Error& error) {
    r->lever_message = error.what();
  }
}

// Centred moving average over +-half samples (clipped at the ends), non-finite samples left out.
std::vector<double> CentredMean(const std::vector<double>& x, std::size_t half) {
  std::vector<double> out(x.size(), kNaN);
  double sum = 0.0;
  std::size_t count = 0, lo = 0, hi = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    for (; hi < x.size() && hi <= k + half; ++hi) {
      if (std::isfinite(x[hi])) sum += x[hi], ++count;
    }
    for (; lo + half < k; ++lo) {
      if (std::isfinite(x[lo])) sum -= x[lo], --count;
    }
    if (count > 0) out[k] = sum / static_cast<double>(count);
  }
  return out;
}

// Tilt-compensated magnetometer heading of the drive from the 2D calibration of the level
// circles. A road grade theta and bank phi (vehicle frame, relative to the level circles) move
// the vertical field V into the horizontal axes: b_xy = h_xy - V (sin theta, sin phi), and the
// accelerometer reads the same tilt as gravity, (g sin theta, g sin phi). So
//   h_xy = W (m_xy - c) + (V / g) (gx, gy),   V = F_h tan(inclination)
// with gx = the speed problem's road gravity p (pitch gyro, GPS speed), high-passed, and gy = the
// lateral accelerometer minus the lever-arm model (omega v + omegadot x_c + b_y + kappa a_x),
// averaged over +-1 s (vibration). Without road pitch or lever arm the missing axis is left
// uncorrected.
void MagnetometerHeading(const OptimiseSettings& o, OptimiseResult* r) {
  const std::size_t n = r->t_s.size();
  std::vector<double> gx(n, 0.0), gy(n, 0.0);
  if (o.mag_tilt_compensation && r->tilt_modelled && !r->speed.road_gravity_mps2.empty()) {
    for (std::size_t k = 0; k < n; ++k) {
      gx[k] =
          signal::InterpolateOne(r->speed.keyframe_time_s, r->speed.road_gravity_mps2, r->t_s[k]);
      if (!std::isfinite(gx[k])) gx[k] = 0.0;
    }
    // High-passed: minus its centred mean over +-60 s. A constant p trades with the accelerometer
    // bias (and the mounting pitch, which the level circles' calibration already contains), and
    // p drifts slowly where the pitch-gyro bias or a bias segment is poorly pinned (measured on
    // the simulated flat city drive: 0.5 deg of slow wander); road grades change faster.
    const std::vector<double> slow =
        CentredMean(gx, static_cast<std::size_t>(std::lround(60.0 / r->imu_dt_s)));
    for (std::size_t k = 0; k < n; ++k) gx[k] -= slow[k];
  }
  if (o.mag_tilt_compensation && r->tilt_modelled && r->lever) {
    // The lever-arm samples cover IMU samples h .. n - h - 1 (h: its derivative half window).
    const std::size_t h = (n - r->lever_samples.size()) / 2;
    std::vector<double> lateral(n, kNaN);
    for (std::size_t j = 0; j < r->lever_samples.size(); ++j) {
      lateral[h + j] = solvers::LateralAccelLeft(*r->lever, r->lever_samples[j]);
    }
    const std::size_t half = std::max<std::size_t>(1, std::lround(1.0 / r->imu_dt_s));
    gy = CentredMean(lateral, half);
    for (double& value : gy) {
      if (!std::isfinite(value)) value = 0.0;
    }
  }
  const double vertical_over_g =
      r->mag.calibration.field_tesla * std::tan(o.inclination_deg * M_PI / 180.0) / kGravityMps2;
  r->mag_yaw_enu_rad.assign(n, kNaN);
  r->mag_yaw_untilted_enu_rad.assign(n, kNaN);
  for (std::size_t k = 0; k < n; ++k) {
    if (!r->mag_xy_tesla[k].allFinite()) continue;
    const Eigen::Vector2d calibrated = r->mag.calibration.Correct(r->mag_xy_tesla[k]);
    const Eigen::Vector2d level = calibrated + vertical_over_g * Eigen::Vector2d(gx[k], gy[k]);
    r->mag_yaw_enu_rad[k] = MagneticYawEnu(level.x(), level.y());
    r->mag_yaw_untilted_enu_rad[k] = MagneticYawEnu(calibrated.x(), calibrated.y());
  }
}

// Step 1 without circles: the same fit on the drive's own horizontal samples (the joint smoother
// refines it). A drive turns through every heading, but unevenly (long straights); the geometric
// fit's distance residual with its robust loss does not weight the sample density the way the
// algebraic circle fit does, and auto keeps a simpler fit (eye, diag) where the arcs do not
// determine the full soft iron.
void CalibrateFromDrive(const Drive& drive, const OptimiseSettings& o, OptimiseResult* r) {
  const auto samples = std::count_if(r->mag_xy_tesla.begin(), r->mag_xy_tesla.end(),
                                     [](const Eigen::Vector2d& m) { return m.allFinite(); });
  if (samples < 10) {
    throw Error("the drive has " + std::to_string(samples) +
                " magnetometer samples: too few to calibrate the magnetometer without a circles "
                "recording");
  }
  CalibrateMagnetometer(drive, o, r);
  r->mag_from_drive = true;
  r->mag_drive_fit = r->mag.calibration;
}

// The joint smoother's IMU noise densities following the IMU rate (RateAwareDensity), and both
// accelerometer axes' from the data at the keyframe scale: the VN-100's density (0.14 mg/sqrt(Hz))
// or, where larger, the scatter of the keyframe windows' means (WindowMeanDensity: in a car
// mostly vibration, 30-50 times the chip's on the real logs, 7 on the simulator's) or the
// rectangle rule's error (a 1 Hz log). The options' fixed densities (0.02, 0.03) had the real
// lateral accelerometer over-weighted 1.3-2x and the simulated one under-weighted 3x.
void RateAwareJointNoise(const OptimiseResult& r, solvers::JointSmootherOptions* options) {
  options->imu.gyro_noise_density_radps_per_sqrt_hz = RateAwareDensity(
      options->imu.gyro_noise_density_radps_per_sqrt_hz, r.gyro_z_radps, r.imu_dt_s);
  constexpr double kChipAccelDensity = 0.14e-3 * kGravityMps2;  // VN-100 [m/s^2/sqrt(Hz)]
  const auto accel = [&](const std::vector<double>& x) {
    const double window = WindowMeanDensity(x, r.imu_dt_s, options->keyframe_stride);
    const double rate = RateAwareDensity(kChipAccelDensity, x, r.imu_dt_s);
    return std::isfinite(window) ? std::max(window, rate) : rate;
  };
  options->imu.accel_noise_density_mps2_per_sqrt_hz = accel(r.accel_x_mps2);
  options->imu.lateral_accel_noise_density_mps2_per_sqrt_hz = accel(r.accel_y_mps2);
}

// The densities given explicitly (> 0) over the defaults and the data's.
void GivenJointDensities(const OptimiseSettings::JointDensities& d,
                         solvers::JointSmootherOptions* o) {
  const auto set = [](double given, double* density) {
    if (given > 0.0) *density = given;
  };
  set(d.motion_m_per_sqrt_s, &o->imu.motion_noise_density_m_per_sqrt_s);
  set(d.gyro_radps_per_sqrt_hz, &o->imu.gyro_noise_density_radps_per_sqrt_hz);
  set(d.gyro_bias_walk_radps2_per_sqrt_hz, &o->imu.gyro_bias_walk_radps2_per_sqrt_hz);
  set(d.accel_mps2_per_sqrt_hz, &o->imu.accel_noise_density_mps2_per_sqrt_hz);
  set(d.lateral_accel_mps2_per_sqrt_hz, &o->imu.lateral_accel_noise_density_mps2_per_sqrt_hz);
  set(d.accel_bias_walk_mps3_per_sqrt_hz, &o->imu.accel_bias_walk_mps3_per_sqrt_hz);
  set(d.mag_heading_rad_per_sqrt_hz, &o->mag.heading_noise_density_rad_per_sqrt_hz);
}

// Appends the wall and CPU time since the last lap (or construction) to `timings` under a stage
// name.
class StageClock {
 public:
  explicit StageClock(std::vector<OptimiseResult::StageTiming>* timings)
      : timings_(timings), last_(std::chrono::steady_clock::now()), last_cpu_(std::clock()) {}
  void Lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    const std::clock_t cpu = std::clock();
    timings_->push_back({stage, std::chrono::duration<double>(now - last_).count(),
                         static_cast<double>(cpu - last_cpu_) / CLOCKS_PER_SEC});
    last_ = now;
    last_cpu_ = cpu;
  }

 private:
  std::vector<OptimiseResult::StageTiming>* timings_;
  std::chrono::steady_clock::time_point last_;
  std::clock_t last_cpu_;
};

// The covariances (globals, positions) of the solved joint smoother at its solution: its problem
// built at `solved` and not solved again (solvers::JointSmootherOptions::solve.run off); only the
// covariance fields of `solved` change.
void AddJointCovariance(const solvers::JointSmootherInput& input,
                        solvers::JointSmootherOptions options,
                        solvers::JointSmootherResult* solved) {
  options.solve.run = false;
  options.covariance.compute = true;
  options.solve.compute_log_evidence = false;
  const solvers::JointSmootherResult at = SmoothDrive(input, options, *solved);
  for (std::size_t g = 0; g < solved->globals.size() && g < at.globals.size(); ++g) {
    solved->globals[g].sigma = at.globals[g].sigma;
    solved->globals[g].ci95_low = at.globals[g].ci95_low;
    solved->globals[g].ci95_high = at.globals[g].ci95_high;
  }
  solved->covariance_keyframes = at.covariance_keyframes;
  solved->position_covariance_m2 = at.position_covariance_m2;
  solved->covariance_message = at.covariance_message;
}

// Step 3's options: the chain's settings over the speed problem's defaults.
solvers::AccelBiasOptions SpeedOptions(const OptimiseSettings& o, const OptimiseResult& r) {
  solvers::AccelBiasOptions options;
  options.keyframe_stride = r.keyframe_stride;
  // Cauchy (redescending): a GPS outlier fix gives speed spikes of 10-20 m/s, which a Huber loss
  // still lets bend a bias segment that nothing else pins.
  options.gps_loss = {"cauchy", 3.0};
  options.gps_speed_sigma_mps = o.speed_gps_sigma_mps;
  options.roll_from_lateral_accel = o.speed_roll_from_lateral_accel;
  options.estimate_gps_speed_sigma = o.speed_gps_sigma_estimate;
  options.solver = o.solver;
  options.solver.max_iterations = std::max(o.solver.max_iterations, 500);
  if (o.rate_aware_noise) {
    options.accel_noise_density_mps2_per_sqrt_hz =
        RateAwareDensity(options.accel_noise_density_mps2_per_sqrt_hz, r.accel_x_mps2, r.imu_dt_s);
  }
  return options;
}

// The lever arm regresses the lateral accelerometer on omega v: a speed whose case roll came
// from that same accelerometer carries its errors into the regressor, and x_c is biased
// (measured on the simulated track drive: -2.8 cm, against -1.5 cm with a speed solved without
// it). So the lever arm gets a speed solved without the lateral accelerometer, keeping its
// posterior for the errors-in-variables covariance (EstimateLever).
// (Its bias sigmas are not used: no ceres::Covariance.)
// `gyro`: the pitch gyro input (null: no tilt modelled); `options`: the speed options, set here
// to the lever arm's. Returns the first of its speed solves.
solvers::AccelBiasResult LeverFromSpeed(const OptimiseSettings& o,
                                        const solvers::AccelBiasInput& speed_input,
                                        const solvers::PitchGyroInput* gyro,
                                        solvers::AccelBiasOptions* options, OptimiseResult* r) {
  solvers::AccelBiasOptions& lever_speed = *options;
  lever_speed.roll_from_lateral_accel = false;
  lever_speed.compute_covariance = false;
  lever_speed.keep_speed_posterior = gyro == nullptr;  // else kept by the second solve below
  const solvers::AccelBiasResult first = EstimateSpeedAndBias(speed_input, lever_speed, gyro);
  EstimateLever(o, first, r);
  // That speed problem's own x_c (-omega^2 x_c) and mounting yaw m (m omega v) are barely
  // determined by the forward data (posterior sigma of x_c decimetres), and their errors make a
  // speed error in every turn that biases the lateral x_c (track drive: -1.5 cm; -0.4 cm with
  // both at the truth). The lateral fit determines both (x_c, m = -kappa) to millimetres: solved
  // again with those as priors (their sandwich sigmas) and the first solve's GPS-speed sigma,
  // and the lever arm refitted.
  if (gyro != nullptr && r->lever && r->lever->covariance) {
    lever_speed.lever_prior_mean_m = r->lever->x_c_m;
    lever_speed.lever_prior_sigma_m = r->lever->x_c_sandwich_sigma_m;
    if (std::isfinite(r->lever->kappa_sigma)) {
      lever_speed.mount_yaw_prior_mean = -r->lever->kappa;
      lever_speed.mount_yaw_prior_sigma = r->lever->kappa_sigma;
    }
    if (std::isfinite(first.gps_speed_sigma_mps)) {
      lever_speed.gps_speed_sigma_mps = first.gps_speed_sigma_mps;
      lever_speed.estimate_gps_speed_sigma = false;
    }
    lever_speed.keep_speed_posterior = true;
    // From the first solve: only the priors of x_c and m changed.
    EstimateLever(o, EstimateSpeedAndBias(speed_input, lever_speed, gyro, &first), r);
  }
  return first;
}

// Step 2's options: the chain's settings over the yaw smoother's defaults; `carried_mag_model`:
// the given constants' magnetometer error model kept as it is.
void SetYawOptions(const OptimiseSettings& o, bool carried_mag_model, OptimiseResult* r) {
  solvers::YawSmootherOptions& yaw_options = r->yaw_options;
  yaw_options.keyframe_stride = r->keyframe_stride;
  yaw_options.mag_sample_interval_s = r->imu_dt_s;
  yaw_options.heading_offset_rad = -o.declination_deg * M_PI / 180.0;
  yaw_options.mag_loss = o.heading_loss;
  yaw_options.solver = o.solver;
  if (o.rate_aware_noise) {
    yaw_options.gyro_noise_density_radps_per_sqrt_hz = RateAwareDensity(
        yaw_options.gyro_noise_density_radps_per_sqrt_hz, r->gyro_z_radps, r->imu_dt_s);
  }
  if (o.given_constants && std::isfinite(o.given_constants->heading_offset_rad)) {
    yaw_options.heading_offset_rad = o.given_constants->heading_offset_rad;
  }
  if (carried_mag_model) yaw_options.mag_error = MagErrorModelOf(*o.given_constants);
}

// Step 5's options: the chain's settings and the earlier steps' results (heading offset, lever
// arm, calibration) over the joint smoother's defaults.
void SetJointOptions(const OptimiseSettings& o, OptimiseResult* r) {
  solvers::JointSmootherOptions& joint_options = r->joint_options;
  joint_options.keyframe_stride = r->keyframe_stride;
  joint_options.mag.sample_interval_s = r->imu_dt_s;
  joint_options.globals.heading_offset_initial_rad = r->yaw_options.heading_offset_rad;
  joint_options.gps.sigma_m = o.gps_sigma_m;
  joint_options.gps.loss = o.gps_loss;
  joint_options.mag.loss = o.heading_loss;
  joint_options.solve.gps_mode = ParseGpsMode(o.gps_mode);
  for (const auto& text : o.outages) joint_options.solve.outages.push_back(ParseOutageWindow(text));
  joint_options.gps.latency_s = 0.0;  // estimated (the GPS time offset)
  joint_options.globals.lever_arm_initial_m = r->lever ? r->lever->x_c_m : 0.0;
  joint_options.solve.settings = o.solver;
  joint_options.mag.estimate_calibration = r->mag_from_drive;
  joint_options.globals.estimate_gyro_scale = o.estimate_gyro_scale;
  joint_options.mag.calibration_initial = r->mag.calibration;
  if (o.rate_aware_noise) RateAwareJointNoise(*r, &joint_options);
  GivenJointDensities(o.joint_densities, &joint_options);
  // auto (gps_bias_sigma_m 0): the white solve first, ApplyGpsErrorModel below.
  joint_options.gps.bias_sigma_m = o.gps_bias_sigma_m;
  joint_options.gps.bias_tau_s = o.gps_bias_tau_s;
  if (o.given_constants) ApplyLearnedConstants(*o.given_constants, &joint_options);
}

// Step 1 from the circles, or the calibration given when there are none.
OptimiseResult Run(const Drive* circles, const solvers::MagCalibration2d* given, const Drive& drive,
                   const OptimiseSettings& o) {
  CheckOptimiseSettings(o);
  if (drive.imu.size() < 2) throw Error("the drive has fewer than 2 IMU samples");
  OptimiseResult r;
  StageClock clock(&r.stage_timings);
  if (circles != nullptr) {
    CalibrateMagnetometer(*circles, o, &r);
  } else if (given != nullptr) {
    r.mag.calibration = *given;
  }
  clock.Lap("magnetometer calibration");
  // gps_mode none: no problem of the chain uses the drive's GPS (stops, speed, joint smoother).
  const bool gps_free = ParseGpsMode(o.gps_mode) == solvers::GpsMode::kNone;
  ExtractSeries(drive, gps_free, &r);
  if (circles == nullptr && given == nullptr) CalibrateFromDrive(drive, o, &r);
  r.keyframe_stride = KeyframeStride(o, r.imu_dt_s);
  clock.Lap("series");

  // 3. Forward speed and accelerometer bias.
  const solvers::AccelBiasOptions speed_options = SpeedOptions(o, r);
  r.tilt_modelled = 1.0 / r.imu_dt_s >= o.min_imu_rate_for_tilt_hz;
  const solvers::PitchGyroInput pitch_gyro{r.gyro_y_radps, r.gyro_z_radps, r.accel_y_mps2};
  const solvers::AccelBiasInput speed_input{
      r.t_s, r.accel_x_mps2, r.stationary,
      gps_free ? std::vector<solvers::SpeedFix>() : r.gps_speed};
  const solvers::PitchGyroInput* gyro = r.tilt_modelled ? &pitch_gyro : nullptr;
  r.speed = EstimateSpeedAndBias(speed_input, speed_options, gyro);
  for (double time : r.t_s) r.speed_series_mps.push_back(r.speed.SpeedAt(time));
  clock.Lap("speed and accelerometer bias");

  // Both kept to the end of the chain: the joint smoother's covariances (ceres::Covariance orders
  // its blocks by address) round alike only on the same heap layout.
  solvers::AccelBiasOptions lever_speed = speed_options;
  const solvers::AccelBiasResult lever_first =
      LeverFromSpeed(o, speed_input, gyro, &lever_speed, &r);
  MagnetometerHeading(o, &r);
  clock.Lap("lever arm (speed solves and fits)");

  // 2. Yaw and gyro bias.
  // Without GPS, a magnetometer error model carried from another drive (learned there with GPS)
  // is kept as it is by both smoothers: this drive's gyro fit is not learned over it.
  const bool carried_mag_model = o.given_constants && CarriesMagErrorModel(*o.given_constants) &&
                                 ParseGpsMode(o.gps_mode) == solvers::GpsMode::kNone;
  SetYawOptions(o, carried_mag_model, &r);
  SetJointOptions(o, &r);  // before the yaw solve: both smoothers share one gyro bias walk
  r.yaw_options.gyro_bias_walk_radps2_per_sqrt_hz =
      r.joint_options.imu.gyro_bias_walk_radps2_per_sqrt_hz;
  const solvers::YawSmootherInput yaw_input{r.t_s, r.gyro_z_radps, r.mag_yaw_enu_rad};
  r.yaw = solvers::SmoothYaw(yaw_input, r.yaw_options);
  clock.Lap("yaw smoother");

  // 5. Joint smoother.
  solvers::JointSmootherOptions& joint_options = r.joint_options;
  // The covariances only of the solution reported: not of the white solve or the re-weighting's
  // re-solves when a later solve replaces them.
  const bool covariance = joint_options.covariance.compute;
  joint_options.covariance.compute = false;
  r.joint = SmoothDrive(r.JointInput(), joint_options);
  clock.Lap("joint smoother");
  // Drive-only calibration (mag_from_drive): the disturbance states and the deviation curve
  // trade with the calibration globals (docs/solvers/mag-error-model.md), so that chain keeps the
  // re-weighting.
  const bool learn = o.mag_error_model == "auto" && !r.mag_from_drive && !carried_mag_model;
  if (learn) LearnMagErrorModel(o, yaw_input, &r);
  if (o.mag_error_model == "reweight" ||
      (o.mag_error_model == "auto" && !learn && !carried_mag_model)) {
    ReweightMagHeading(o, yaw_input, &r);
  }
  clock.Lap("magnetometer error model");
  // The gyro bias walk of both smoothers (the magnetometer's disturbances modelled by now, so the
  // bias walk is not asked to explain them).
  solvers::GyroBiasWalkSettings walk = o.gyro_bias_walk;
  walk.learn =
      walk.learn && !(o.joint_densities.gyro_bias_walk_radps2_per_sqrt_hz > 0.0) &&
      !(o.given_constants && std::isfinite(o.given_constants->gyro_bias_walk_radps2_per_sqrt_hz));
  r.gyro_bias_walk = LearnGyroBiasWalk(walk, r.JointInput(), &joint_options, &r.joint);
  if (r.gyro_bias_walk.learned) {
    r.yaw_options.gyro_bias_walk_radps2_per_sqrt_hz =
        joint_options.imu.gyro_bias_walk_radps2_per_sqrt_hz;
    r.yaw = solvers::SmoothYaw(yaw_input, r.yaw_options);
  }
  clock.Lap("gyro bias walk");
  joint_options.covariance.compute = covariance;
  r.gps_error_model =
      ApplyGpsErrorModel(GpsErrorSettings(o), r.JointInput(), &joint_options, &r.joint);
  clock.Lap("GPS error model");
  if (covariance && r.gps_error_model.passes == 0) {
    AddJointCovariance(r.JointInput(), joint_options, &r.joint);
    clock.Lap("joint covariance");
  }
  if (r.mag_from_drive) {
    // The refined calibration from here on; the magnetic yaw series again with it (the yaw
    // smoother of step 2 keeps the drive fit's).
    r.mag.calibration = r.joint.mag_calibration;
    MagnetometerHeading(o, &r);
  }
  return r;
}

}  // namespace

std::string DescribeStageTimings(const OptimiseResult& result) {
  std::vector<std::string> items;
  double total = 0.0, total_cpu = 0.0;
  const auto item = [](const std::string& name, double wall_s, double cpu_s) {
    return name + " " + Fixed(wall_s, 2) + " s (" + Fixed(cpu_s, 2) + " s CPU)";
  };
  for (const OptimiseResult::StageTiming& t : result.stage_timings) {
    items.push_back(item(t.stage, t.seconds, t.cpu_seconds));
    total += t.seconds;
    total_cpu += t.cpu_seconds;
  }
  items.push_back(item("total", total, total_cpu));
  return Join(items);
}

OptimiseResult RunOptimisePipeline(const Drive& circles, const Drive& drive,
                                   const OptimiseSettings& o) {
  return Run(&circles, nullptr, drive, o);
}

OptimiseResult RunOptimisePipeline(const solvers::MagCalibration2d& calibration, const Drive& drive,
                                   const OptimiseSettings& o) {
  return Run(nullptr, &calibration, drive, o);
}

OptimiseResult RunOptimisePipeline(const Drive& drive, const OptimiseSettings& o) {
  return Run(nullptr, nullptr, drive, o);
}

}  // namespace nav::pipeline
