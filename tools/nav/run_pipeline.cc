#include "run_pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include <sys/wait.h>

#include "nav/closed_form/series.h"
#include "nav/core/error.h"
#include "nav/core/time.h"
#include "nav/metrics/closed_form_output.h"
#include "nav/signal/signal.h"
#include "run_internal.h"

namespace nav::cli {

namespace fs = std::filesystem;
using run::ComparisonRow;
using run::Optimised;
using run::Progress;
using run::RunData;

namespace run {

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

std::string ComparisonRow::Best() const {
  const std::pair<double, const char*> candidates[] = {
      {closed_form, "closed_form"}, {optimised, "optimised"}, {onboard, "onboard"}};
  const char* best = "";
  double best_value = kNaN;
  int finite = 0;
  for (const auto& [value, name] : candidates) {
    if (!std::isfinite(value)) continue;
    ++finite;
    if (!std::isfinite(best_value) || std::abs(value) < std::abs(best_value)) {
      best_value = value;
      best = name;
    }
  }
  return finite >= 2 ? best : "";
}

void Progress::Begin(const std::string& stage) {
  stage_ = stage;
  ++index_;
  start_ = std::chrono::steady_clock::now();
}

void Progress::End(const std::string& detail) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  timings_.push_back({stage_, seconds});
  if (verbosity_ < 1) return;
  std::ostringstream line;
  line << "[" << std::setw(2) << index_ << "/" << stages_ << "] " << std::left << std::setw(28)
       << stage_ << std::right << std::fixed << std::setprecision(2) << std::setw(7) << seconds
       << " s";
  if (!detail.empty()) line << "  " << detail;
  log_ << line.str() << "\n" << std::flush;
}

void Progress::Solver(const std::string& name, const ceres::Solver::Summary& s) {
  if (verbosity_ < 1) return;
  const double last_step = s.iterations.empty() ? kNaN : s.iterations.back().step_norm;
  log_ << "        " << name << ": " << s.iterations.size() << " iterations, cost "
       << Number(s.initial_cost) << " -> " << Number(s.final_cost) << ", last step "
       << Number(last_step) << ", " << ceres::TerminationTypeToString(s.termination_type) << "\n";
  if (verbosity_ < 2) return;
  for (const ceres::IterationSummary& it : s.iterations) {
    log_ << "          iter " << std::setw(3) << it.iteration << "  cost " << Number(it.cost)
         << "  |step| " << Number(it.step_norm) << "  |gradient| " << Number(it.gradient_norm)
         << "\n";
  }
}

void Progress::Note(const std::string& text) {
  if (verbosity_ >= 1) log_ << "        " << text << "\n";
}

void Progress::Verbose(const std::string& text) {
  if (verbosity_ >= 2) log_ << "        " << text << "\n";
}

SolverRecord RecordSolver(const std::string& name, const ceres::Solver::Summary& summary) {
  SolverRecord record{name, summary.BriefReport(), {}};
  for (const ceres::IterationSummary& it : summary.iterations) {
    record.iterations.push_back(std::to_string(it.iteration) + " " + Number(it.cost) + " " +
                                Number(it.step_norm) + " " + Number(it.gradient_norm));
  }
  return record;
}

}  // namespace run

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// ---- Input checks with messages for users ------------------------------------------------------

void RequireFilesExist(const std::vector<std::string>& paths, const std::string& option) {
  for (const std::string& path : paths) {
    if (!fs::exists(path)) {
      throw Error(option + " " + path +
                  ": no such file or folder. Check the path (several files of one recording are "
                  "given by repeating " +
                  option + ")");
    }
  }
}

// How far the circles recording turned: the span of the integrated gyro yaw [rad], and the share
// of 10-degree sectors the (mid-range centred) horizontal field visits.
void RequireTurning(const closed_form::ImuArrays& c, const std::string& what) {
  const std::vector<double> yaw = signal::CumulativeTrapezoid(c.t_s, c.gyro_z_radps);
  double lo = 0.0, hi = 0.0;
  for (double v : yaw) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.mag_x_tesla[i]) || !std::isfinite(c.mag_y_tesla[i])) continue;
    x_lo = std::min(x_lo, c.mag_x_tesla[i]), x_hi = std::max(x_hi, c.mag_x_tesla[i]);
    y_lo = std::min(y_lo, c.mag_y_tesla[i]), y_hi = std::max(y_hi, c.mag_y_tesla[i]);
  }
  std::vector<bool> sector(36, false);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.mag_x_tesla[i]) || !std::isfinite(c.mag_y_tesla[i])) continue;
    const double a =
        std::atan2(c.mag_y_tesla[i] - 0.5 * (y_lo + y_hi), c.mag_x_tesla[i] - 0.5 * (x_lo + x_hi));
    sector[std::min<std::size_t>(35, static_cast<std::size_t>((a + M_PI) / (2 * M_PI) * 36))] =
        true;
  }
  const auto visited = std::count(sector.begin(), sector.end(), true);
  const double turned_deg = (hi - lo) * kDegPerRad;
  if (turned_deg < 300.0 && visited < 30) {
    std::ostringstream s;
    s << what << " does not turn: the gyro yaw spans " << std::fixed << std::setprecision(0)
      << turned_deg << " deg and the magnetometer visits " << visited
      << " of 36 directions. The calibration needs full circles (the lab: 4-5 slow circles in an "
         "open space); record them again, or give --calibration-file from an earlier run";
    throw Error(s.str());
  }
}

// ---- Optimisation ------------------------------------------------------------------------------

solvers::MagCalibration2d FromSaved(const SavedCalibration& s) {
  solvers::MagCalibration2d c;
  c.hard_iron_tesla = Eigen::Vector2d(s.hard_iron_x_tesla, s.hard_iron_y_tesla);
  c.soft_iron << s.w11, s.w12, s.w12, s.w22;
  c.field_tesla = s.field_tesla;
  return c;
}

std::vector<double> MagYaw(const solvers::MagCalibration2d& c, const std::vector<double>& x,
                           const std::vector<double>& y) {
  std::vector<double> yaw(x.size(), kNaN);
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      yaw[i] = solvers::CalibratedYawEnu(c, Eigen::Vector2d(x[i], y[i]));
    }
  }
  // Unwrap the finite part (NaN gaps keep their place).
  std::vector<double> finite;
  for (double v : yaw) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  signal::UnwrapInPlace(finite);
  for (std::size_t i = 0, k = 0; i < yaw.size(); ++i) {
    if (std::isfinite(yaw[i])) yaw[i] = finite[k++];
  }
  return yaw;
}

void FitMagnetometer(const RunData& data, const SavedCalibration* saved, Optimised& o,
                     Progress& progress) {
  const OptimiseSettings& s = data.options->optimise;
  if (!data.has_circles) {
    o.mag_calibration = FromSaved(*saved);
    progress.Note("magnetometer calibration from " + data.options->calibration_file);
    return;
  }
  const closed_form::ImuArrays& c = data.closed_form.circles;
  std::vector<Eigen::Vector2d> xy;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (std::isfinite(c.mag_x_tesla[i]) && std::isfinite(c.mag_y_tesla[i])) {
      xy.emplace_back(c.mag_x_tesla[i], c.mag_y_tesla[i]);
    }
  }
  solvers::MagCalibrationOptions options;
  options.fit_type = solvers::ParseMagFitType(s.mag_fit);
  options.noise_density_tesla_per_sqrt_hz = s.mag_noise_density;
  options.sample_interval_s = c.median_dt_s > 0.0 ? c.median_dt_s : 0.025;
  options.loss = s.mag_loss;
  options.solver = s.solver;
  options.solver.linear_solver = "dense_qr";
  // Started from this run's closed-form calibration (the closed form is the initial guess).
  o.mag_fit = solvers::FitMagEllipse(
      xy, options, solvers::InitialFromClosedForm(data.closed_form.calibration.calibration, xy));
  o.mag_calibration = o.mag_fit->calibration;
  o.circles_mag_yaw_rad = MagYaw(o.mag_calibration, c.mag_x_tesla, c.mag_y_tesla);
  progress.Solver("magnetometer fit (" + solvers::MagFitTypeName(o.mag_fit->fit_type) + ")",
                  o.mag_fit->summary);
  o.solver_records.push_back(run::RecordSolver("magnetometer fit", o.mag_fit->summary));
}

// Per GPS fix of the closed-form GPS series (metres east/north of the first fix, UTM), with the
// HDOP of the Drive's fix at the same time.
void GpsInputs(const RunData& data, Optimised& o) {
  const closed_form::GpsArrays& g = data.closed_form.gps;
  std::map<long long, double> hdop;
  for (const GpsFix& fix : data.drive.gps.fixes) {
    hdop[static_cast<long long>(fix.time_ns - data.closed_form.t0_ns)] = fix.hdop;
  }
  for (std::size_t i = 0; i < g.size(); ++i) {
    const auto it = hdop.find(std::llround(g.t_s[i] * 1e9));
    const double h = it != hdop.end() ? it->second : kNaN;
    o.gps.push_back({g.t_s[i], Eigen::Vector2d(g.east_m[i], g.north_m[i]),
                     std::isfinite(h) && h > 0.0 ? h : 1.0});
  }
  // GPS speed between consecutive fixes (closed-form step 7's series), plausible intervals only.
  const closed_form::GpsVelocityResult& v = data.closed_form.gps_velocity;
  const std::vector<bool> plausible = metrics::PlausibleGpsIntervals(
      v.t_s, v.speed_mps, data.options->metrics.heading.max_speed_change_mps2);
  for (std::size_t i = 0; i < v.t_s.size(); ++i) {
    if (plausible[i] && v.dt_s[i] < 3.0) o.gps_speed.push_back({v.t_s[i], v.speed_mps[i]});
  }
}

solvers::JointSmootherOptions JointOptions(const RunOptions& options, double dt) {
  const OptimiseSettings& s = options.optimise;
  solvers::JointSmootherOptions j;
  j.keyframe_stride = s.keyframe_stride;
  j.mag_sample_interval_s = dt;
  j.heading_offset_initial_rad = -s.declination_deg / kDegPerRad;
  j.gps_sigma_m = s.gps_sigma_m;
  j.gps_loss = s.gps_loss;
  j.mag_loss = s.heading_loss;
  j.solver = solvers::JointSolverSettings();
  j.solver.max_iterations = s.solver.max_iterations;
  j.solver.threads = s.solver.threads;
  j.solver.report_progress = s.solver.report_progress;
  return j;
}

// The joint smoother as an OutageEstimator: outages of one duration are solved in groups of
// windows at least `duration + 60 s` apart (one Ceres solve per group, GPS withheld in every
// window of the group), so each outage's answer uses no GPS inside it and the nearest other
// withheld window is a minute of GPS away. Results are cached per group.
class JointOutageEstimator {
 public:
  JointOutageEstimator(const solvers::JointSmootherInput& input,
                       solvers::JointSmootherOptions options, const metrics::OutageOptions& o,
                       double first_fix_s, double last_fix_s, Progress& progress,
                       std::size_t* solves)
      : input_(input),
        options_(std::move(options)),
        outage_(o),
        first_(first_fix_s + o.margin_s),
        last_(last_fix_s),
        progress_(progress),
        solves_(solves) {}

  std::vector<metrics::Position2d> operator()(const metrics::Outage& outage,
                                              const std::vector<double>& t_s) {
    const double duration = outage.end_s - outage.start_s;
    const int group_count =
        std::max(1, static_cast<int>(std::ceil((duration + 60.0) / outage_.spacing_s)));
    const long k = std::lround((outage.start_s - first_) / outage_.spacing_s);
    const int group = static_cast<int>(((k % group_count) + group_count) % group_count);
    const std::pair<long, int> key{std::lround(duration * 1000.0), group};
    auto it = cache_.find(key);
    if (it == cache_.end()) {
      solvers::JointSmootherOptions options = options_;
      options.gps_mode = solvers::GpsMode::kOutages;
      options.solver.report_progress = false;
      options.compute_covariance = false;
      for (long j = group; first_ + j * outage_.spacing_s + duration <= last_; j += group_count) {
        options.outages.push_back(
            {first_ + j * outage_.spacing_s, first_ + j * outage_.spacing_s + duration});
      }
      // The outage asked for is always withheld (its placement is the caller's).
      options.outages.push_back({outage.start_s, outage.end_s});
      it = cache_.emplace(key, solvers::SmoothDrive(input_, options)).first;
      ++*solves_;
      progress_.Verbose("outage group " + run::Number(duration) + " s #" + std::to_string(group) +
                        ": " + std::to_string(options.outages.size()) + " windows, " +
                        std::to_string(it->second.summary.iterations.size()) +
                        " iterations, cost " + run::Number(it->second.summary.final_cost));
    }
    std::vector<metrics::Position2d> out;
    for (double t : t_s) {
      const Eigen::Vector2d p = it->second.PositionAt(t);
      out.push_back({p.x(), p.y()});
    }
    return out;
  }

 private:
  const solvers::JointSmootherInput& input_;
  solvers::JointSmootherOptions options_;
  metrics::OutageOptions outage_;
  double first_, last_;
  Progress& progress_;
  std::size_t* solves_;
  std::map<std::pair<long, int>, solvers::JointSmootherResult> cache_;
};

void OptimiseDrive(RunData& data, Progress& progress) {
  const RunOptions& options = *data.options;
  const OptimiseSettings& s = options.optimise;
  const closed_form::ClosedFormResult& cf = data.closed_form;
  Optimised& o = data.optimised;
  const closed_form::ImuArrays& imu = cf.imu;
  const double dt = imu.median_dt_s > 0.0 ? imu.median_dt_s : 0.025;
  o.mag_yaw_rad = MagYaw(o.mag_calibration, imu.mag_x_tesla, imu.mag_y_tesla);
  GpsInputs(data, o);
  // One stop detector for both methods: the closed-form pipeline's (IMU quiet and GPS slow).
  const std::vector<bool>& stationary = cf.stationary.stationary;

  // Yaw and gyro bias.
  solvers::YawSmootherOptions yaw_options;
  yaw_options.keyframe_stride = s.keyframe_stride;
  yaw_options.mag_sample_interval_s = dt;
  yaw_options.heading_offset_rad = -s.declination_deg / kDegPerRad;
  yaw_options.mag_loss = s.heading_loss;
  yaw_options.solver = s.solver;
  o.yaw = solvers::SmoothYaw({imu.t_s, imu.gyro_z_radps, o.mag_yaw_rad}, yaw_options);
  o.yaw_unwrapped_rad = signal::Unwrap(o.yaw.yaw_enu_rad);
  progress.Solver("yaw smoother", o.yaw.summary);
  o.solver_records.push_back(run::RecordSolver("yaw smoother", o.yaw.summary));

  // Forward speed and accelerometer bias segments (the closed form's pitch-aligned accel).
  solvers::AccelBiasOptions speed_options;
  speed_options.keyframe_stride = s.keyframe_stride;
  speed_options.gps_loss = s.gps_loss;
  speed_options.solver = s.solver;
  o.speed = solvers::EstimateSpeedAndBias(
      {imu.t_s, cf.forward_velocity.accel_aligned_mps2, stationary, o.gps_speed}, speed_options);
  progress.Solver("speed and accelerometer bias", o.speed.summary);
  progress.Note(o.speed.message);
  o.solver_records.push_back(run::RecordSolver("speed and accelerometer bias", o.speed.summary));

  // Lever arm x_c with the optimised speed.
  std::vector<double> speed_series;
  for (double t : imu.t_s) speed_series.push_back(o.speed.SpeedAt(t));
  const int half_window = std::max(1, static_cast<int>(std::lround(s.lever_arm_window_s / dt)));
  o.lever_samples = solvers::LeverArmSamplesFromSeries(imu.t_s, imu.gyro_z_radps, speed_series,
                                                       imu.accel_y_mps2, half_window);
  solvers::LeverArmOptions lever_options;
  lever_options.sample_interval_s = dt;
  lever_options.initial_x_c_m = std::isfinite(cf.lever_arm.least_squares_m)
                                    ? cf.lever_arm.least_squares_m
                                    : 0.0;  // the closed form's LS value as initial guess
  try {
    o.lever = solvers::EstimateLeverArm(o.lever_samples, lever_options);
    o.lever_mean_of_ratio_m = solvers::LeverArmMeanOfRatio(o.lever_samples, 1e-3);
    progress.Solver("lever arm", o.lever->summary);
    o.solver_records.push_back(run::RecordSolver("lever arm", o.lever->summary));
  } catch (const Error& error) {
    o.lever_message = error.what();
    progress.Note("lever arm not estimated: " + o.lever_message);
  }

  // Joint smoother, all GPS.
  const solvers::JointSmootherInput input{
      imu.t_s,          imu.gyro_z_radps, cf.forward_velocity.accel_aligned_mps2,
      o.mag_yaw_rad,    stationary,       o.gps,
      imu.accel_y_mps2, imu.gyro_x_radps, imu.gyro_y_radps};
  const solvers::JointSmootherOptions joint_options = JointOptions(options, dt);
  o.joint = solvers::SmoothDrive(input, joint_options);
  o.joint_yaw_unwrapped_rad = signal::Unwrap(o.joint.yaw_enu_rad);
  for (const Eigen::Vector2d& p : o.joint.position_enu_m) {
    o.joint_east_m.push_back(p.x());
    o.joint_north_m.push_back(p.y());
  }
  progress.Solver("joint smoother", o.joint.summary);
  o.solver_records.push_back(run::RecordSolver("joint smoother", o.joint.summary));
}

void OutageStage(RunData& data, Progress& progress) {
  Optimised& o = data.optimised;
  const closed_form::ClosedFormResult& cf = data.closed_form;
  const closed_form::ImuArrays& imu = cf.imu;
  const double dt = imu.median_dt_s > 0.0 ? imu.median_dt_s : 0.025;
  const solvers::JointSmootherInput input{
      imu.t_s,          imu.gyro_z_radps,         cf.forward_velocity.accel_aligned_mps2,
      o.mag_yaw_rad,    cf.stationary.stationary, o.gps,
      imu.accel_y_mps2, imu.gyro_x_radps,         imu.gyro_y_radps};
  JointOutageEstimator estimator(input, JointOptions(*data.options, dt),
                                 data.options->metrics.outage, cf.gps.t_s.front(),
                                 cf.gps.t_s.back(), progress, &o.outage_solves);
  o.outages = metrics::OutageErrors(
      cf.gps.t_s, cf.gps.east_m, cf.gps.north_m,
      [&estimator](const metrics::Outage& outage, const std::vector<double>& t) {
        return estimator(outage, t);
      },
      data.options->metrics.outage);
}

// ---- Comparison --------------------------------------------------------------------------------

metrics::HeadingMetrics Heading(const RunData& d, const std::vector<double>& t,
                                const std::vector<double>& yaw) {
  const closed_form::GpsVelocityResult& v = d.closed_form.gps_velocity;
  return metrics::HeadingAgainstCourse(t, yaw, v.t_s, v.course_enu_rad, v.speed_mps,
                                       d.options->metrics.heading);
}

void Compare(RunData& d) {
  const metrics::MetricsTable& m = d.closed_form_metrics;
  const closed_form::ClosedFormResult& cf = d.closed_form;
  const Optimised& o = d.optimised;
  auto add = [&d](ComparisonRow row) { d.comparison.push_back(std::move(row)); };
  const double onboard_rms = m.Get("heading", "rms", "onboard");
  const double onboard_p95 = m.Get("heading", "p95", "onboard");

  if (cf.calibrated && o.mag_fit) {
    const closed_form::ImuArrays& c = cf.circles;
    const std::vector<double> gyro = signal::CumulativeTrapezoid(c.t_s, c.gyro_z_radps);
    std::vector<double> ux, uy;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector2d u =
          o.mag_calibration.soft_iron *
          (Eigen::Vector2d(c.mag_x_tesla[i], c.mag_y_tesla[i]) - o.mag_calibration.hard_iron_tesla);
      ux.push_back(u.x());
      uy.push_back(u.y());
    }
    const metrics::MagQuality q =
        metrics::MagnetometerQuality(ux, uy, c.t_s, o.circles_mag_yaw_rad, gyro);
    add({"magnetometer", "circles_cv", "-", "calibrated", "ellipse_fit",
         m.Get("magnetometer", "circles_cv", "calibrated"), q.cv, kNaN});
    add({"magnetometer", "circles_heading_rms_vs_gyro", "deg", "calibrated", "ellipse_fit",
         m.Get("magnetometer", "circles_heading_rms_vs_gyro", "calibrated"), q.heading_rms_deg,
         kNaN});
  }
  if (cf.gps.size() < 2) return;
  if (cf.has_mag) {
    const metrics::HeadingMetrics h = Heading(d, cf.imu.t_s, o.mag_yaw_rad);
    add({"heading", "rms", "deg", "mag_calibrated", "mag_ellipse_fit",
         m.Get("heading", "rms", "mag_calibrated"), h.rms_deg, kNaN});
  }
  const metrics::HeadingMetrics yaw = Heading(d, o.yaw.keyframe_time_s, o.yaw_unwrapped_rad);
  add({"heading", "rms", "deg", "complementary", "yaw_smoother",
       m.Get("heading", "rms", "complementary"), yaw.rms_deg, onboard_rms});
  add({"heading", "p95", "deg", "complementary", "yaw_smoother",
       m.Get("heading", "p95", "complementary"), yaw.p95_deg, onboard_p95});
  const metrics::HeadingMetrics joint =
      Heading(d, o.joint.keyframe_time_s, o.joint_yaw_unwrapped_rad);
  add({"heading", "rms", "deg", "complementary", "joint_smoother",
       m.Get("heading", "rms", "complementary"), joint.rms_deg, onboard_rms});
  add({"heading", "p95", "deg", "complementary", "joint_smoother",
       m.Get("heading", "p95", "complementary"), joint.p95_deg, onboard_p95});

  // Speed against the plausible GPS intervals (the closed-form metric's reference).
  std::vector<double> ref_t, ref_v;
  for (const solvers::SpeedFix& f : o.gps_speed) {
    ref_t.push_back(f.time_s);
    ref_v.push_back(f.speed_mps);
  }
  const metrics::SpeedMetrics speed =
      metrics::SpeedAgainstReference(o.speed.keyframe_time_s, o.speed.speed_mps, ref_t, ref_v);
  add({"speed", "rmse", "m/s", "accelerometer", "speed_bias_solver",
       m.Get("speed", "rmse", "accelerometer"), speed.rmse_mps, kNaN});
  const metrics::SpeedMetrics joint_speed =
      metrics::SpeedAgainstReference(o.joint.keyframe_time_s, o.joint.speed_mps, ref_t, ref_v);
  add({"speed", "rmse", "m/s", "accelerometer", "joint_smoother",
       m.Get("speed", "rmse", "accelerometer"), joint_speed.rmse_mps, kNaN});

  for (const metrics::OutageDurationMetrics& out : o.outages) {
    const std::string name = "outage_" + run::Number(out.duration_s) + "s";
    add({"gps_outage", name + "_mean", "m", "dr", "joint_smoother",
         m.Get("gps_outage", name + "_mean", "dr"), out.mean_error_m, kNaN});
    add({"gps_outage", name + "_max", "m", "dr", "joint_smoother",
         m.Get("gps_outage", name + "_max", "dr"), out.max_error_m, kNaN});
  }
}

// Constants with their 95 % intervals where the solver gives a covariance.
void Constants(RunData& d) {
  d.constants = metrics::ClosedFormConstants(d.closed_form);
  const Optimised& o = d.optimised;
  auto add = [&d](const std::string& name, double value, const std::string& unit) {
    d.constants.push_back({"constant", name, "optimised", value, unit});
  };
  const solvers::MagCalibration2d& c = o.mag_calibration;
  add("hard_iron_x", c.hard_iron_tesla.x(), "T");
  add("hard_iron_y", c.hard_iron_tesla.y(), "T");
  add("soft_iron_w11", c.soft_iron(0, 0), "-");
  add("soft_iron_w12", c.soft_iron(0, 1), "-");
  add("soft_iron_w22", c.soft_iron(1, 1), "-");
  add("field_horizontal", c.field_tesla, "T");
  if (o.mag_fit && o.mag_fit->covariance) {
    const Eigen::MatrixXd& cov = *o.mag_fit->covariance;
    for (std::size_t i = 0; i < o.mag_fit->parameter_names.size(); ++i) {
      const std::string& name = o.mag_fit->parameter_names[i];
      const double sigma =
          std::sqrt(cov(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)));
      // The hard-iron and field coordinates are in tesla: their 95 % interval is value -+ 1.96 s.
      double value = kNaN;
      if (name == "hard_iron_x") value = c.hard_iron_tesla.x();
      if (name == "hard_iron_y") value = c.hard_iron_tesla.y();
      if (name == "field") value = c.field_tesla;
      if (std::isfinite(value)) {
        const std::string key = name == "field" ? "field_horizontal" : name;
        d.intervals.push_back({key, "[" + run::Number(value - 1.96 * sigma) + ", " +
                                        run::Number(value + 1.96 * sigma) + "]"});
      }
    }
  }
  if (o.lever) {
    add("x_c", o.lever->x_c_m, "m");
    add("lateral_accel_bias", o.lever->b_y_mps2, "m/s^2");
    if (std::isfinite(o.lever->x_c_ci95_low_m)) {
      d.intervals.push_back({"x_c", "[" + run::Number(o.lever->x_c_ci95_low_m) + ", " +
                                        run::Number(o.lever->x_c_ci95_high_m) + "]"});
    }
    if (o.lever->covariance) {
      const double sigma = std::sqrt((*o.lever->covariance)(1, 1));
      d.intervals.push_back(
          {"lateral_accel_bias", "[" + run::Number(o.lever->b_y_mps2 - 1.96 * sigma) + ", " +
                                     run::Number(o.lever->b_y_mps2 + 1.96 * sigma) + "]"});
    }
  }
  add("heading_offset", o.joint.heading_offset_rad * kDegPerRad, "deg");
  add("accel_bias_segments", static_cast<double>(o.speed.biases.size()), "-");
}

// ---- Figures -----------------------------------------------------------------------------------

void MakeFigures(RunData& d, const std::string& dir, Progress& progress) {
  const RunOptions& options = *d.options;
  if (!options.figures) {
    d.figures_message = "figures were switched off (--figures false)";
    return;
  }
  const std::string script = run::FindPlotScript(options);
  if (script.empty()) {
    d.figures_message =
        "the plotting script tools/plot/nav_plot.py was not found next to the nav executable or "
        "in the installed share folder (give --plot-script PATH)";
    return;
  }
  std::string python = options.python;
  if (python.empty()) {
    // The first interpreter on the list that has matplotlib and numpy (a pyenv or venv python3
    // on PATH often has neither; Debian's /usr/bin/python3 with python3-matplotlib does).
    for (const char* candidate : {"python3", "/usr/bin/python3"}) {
      const std::string probe =
          std::string("\"") + candidate + "\" -c \"import matplotlib, numpy\" > /dev/null 2>&1";
      if (std::system(probe.c_str()) == 0) {
        python = candidate;
        break;
      }
    }
    if (python.empty()) {
      d.figures_message =
          "no python3 with matplotlib and numpy was found (tried python3 on PATH and "
          "/usr/bin/python3). Install them (Debian: apt-get install python3-matplotlib "
          "python3-numpy, or tools/install_deps.sh) or give --python PATH, then run again";
      return;
    }
  }
  const std::string log_path = (fs::path(dir) / "figures.log").string();
  const std::string command =
      "\"" + python + "\" \"" + script + "\" \"" + dir + "\" > \"" + log_path + "\" 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream log(log_path);
  std::string line, last;
  while (std::getline(log, line)) {
    if (line.rfind("wrote ", 0) == 0) {
      d.figures_written.push_back(line.substr(6));
    } else if (!line.empty()) {
      last = line;
      progress.Verbose("plot: " + line);
    }
  }
  // nav_plot.py: 0 every figure drawn, 1 some skipped (their inputs absent), 3 no matplotlib.
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code == 1 && !d.figures_written.empty()) {
    d.figures_message = std::to_string(std::size_t{17} - d.figures_written.size()) +
                        " figures could not be drawn (their inputs are absent, e.g. without a "
                        "circles recording); figures.log names them: " +
                        last;
  } else if (code != 0) {
    d.figures_message = "the plotting script failed (" + python + " " + script + "): " + last +
                        ". Install python3 and matplotlib (Debian: apt-get install python3 "
                        "python3-matplotlib python3-numpy, or tools/install_deps.sh); "
                        "figures.log has the details";
  }
  d.files.push_back("figures.log");
}

std::string Seconds(double s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << s;
  return out.str();
}

std::string TempFolderFor(const fs::path& out) {
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  for (int i = 0;; ++i) {
    const fs::path candidate =
        parent / ("." + out.filename().string() + ".incomplete-" + std::to_string(i));
    if (!fs::exists(candidate)) return candidate.string();
  }
}

// The output folder may be replaced only when it is absent, empty or an earlier nav run's.
void CheckReplaceable(const fs::path& out) {
  if (!fs::exists(out)) return;
  if (!fs::is_directory(out)) {
    throw Error("--out " + out.string() + " exists and is not a folder: choose another --out");
  }
  if (fs::is_empty(out) || fs::exists(out / "nav-run.txt")) return;
  throw Error("--out " + out.string() +
              " exists and holds files that nav run did not write: choose another --out or "
              "remove the folder");
}

void RunStages(RunData& d, const std::string& dir, Progress& progress) {
  const RunOptions& options = *d.options;
  SavedCalibration saved;

  // 1. Load.
  progress.Begin("load calibration");
  if (!options.calibration_logs.empty()) {
    RequireFilesExist(options.calibration_logs, "--calibration");
    d.circles = LoadDrive(options.calibration_logs, options.load);
    d.has_circles = true;
    if (d.circles.imu.empty()) {
      throw Error("the calibration recording (" + options.calibration_logs.front() +
                  ") has no IMU samples: give the circles log that holds the VN-100 data "
                  "(nav inspect shows what a log holds)");
    }
    const closed_form::ImuArrays c =
        closed_form::ExtractImu(d.circles.imu, d.circles.imu.samples.front().time_ns);
    if (!c.HasMag()) {
      throw Error("the calibration recording (" + options.calibration_logs.front() +
                  ") has no magnetometer samples: the circles must be recorded with the VN-100's "
                  "magnetometer ($VNYMR or a MagneticField topic); nav inspect shows its streams");
    }
    RequireTurning(c, "the calibration recording (" + options.calibration_logs.front() + ")");
    progress.End(std::to_string(d.circles.imu.size()) + " IMU samples, " +
                 std::to_string(d.circles.metadata.warnings.size()) + " warnings");
  } else {
    saved = ReadCalibrationFile(options.calibration_file);
    progress.End("calibration from " + options.calibration_file);
  }
  progress.Begin("load drive");
  RequireFilesExist(options.drive_logs, "--drive");
  d.drive = LoadDrive(options.drive_logs, options.load);
  if (d.drive.imu.size() < 2) {
    throw Error("the drive (" + options.drive_logs.front() +
                ") has no IMU samples: nav run needs the VN-100's accelerometer and gyro on the "
                "drive (give the IMU file too when IMU and GPS are separate files)");
  }
  std::size_t fixes = 0;
  for (const GpsFix& f : d.drive.gps.fixes) {
    fixes += std::isfinite(f.latitude_deg) && std::isfinite(f.longitude_deg) ? 1 : 0;
  }
  if (fixes < 2) {
    throw Error("the drive (" + options.drive_logs.front() +
                ") has no GPS fix: nav run aligns and judges every estimate against GPS. Give "
                "the GPS file of the drive too (repeat --drive), choose the topic with "
                "--gps-topic, or check the puck had a fix (GGA quality > 0)");
  }
  progress.End(std::to_string(d.drive.imu.size()) + " IMU samples, " + std::to_string(fixes) +
               " GPS fixes, " + std::to_string(d.drive.metadata.warnings.size()) + " warnings");

  // 2. Closed form.
  progress.Begin("closed-form pipeline");
  closed_form::ClosedFormOptions cf_options = options.closed_form;
  if (!d.has_circles) cf_options.given_calibration = saved.closed_form;
  closed_form::ClosedFormPipeline(cf_options)
      .Run(d.has_circles ? &d.circles : nullptr, d.drive, &d.closed_form);
  d.closed_form_metrics = metrics::EvaluateClosedForm(d.closed_form, options.metrics);
  for (const std::string& path : metrics::WriteClosedFormFiles(
           d.closed_form, d.closed_form_metrics, (fs::path(dir) / "closed_form").string())) {
    d.files.push_back(fs::relative(path, dir).string());
  }
  progress.End(std::to_string(d.closed_form.warnings.size()) + " warnings, x_c (mean) " +
               run::Number(d.closed_form.lever_arm.x_c_m) + " m");

  // 3. Optimisation.
  progress.Begin("magnetometer calibration");
  FitMagnetometer(d, d.has_circles ? nullptr : &saved, d.optimised, progress);
  progress.End();
  progress.Begin("optimisation (drive)");
  OptimiseDrive(d, progress);
  progress.End("heading offset " + run::Number(d.optimised.joint.heading_offset_rad * kDegPerRad) +
               " deg");
  progress.Begin("GPS-outage re-solves");
  if (options.optimise.outage_solves) {
    OutageStage(d, progress);
    progress.End(std::to_string(d.optimised.outage_solves) + " joint-smoother solves");
  } else {
    progress.End("skipped (--outage-solves false)");
  }

  // 4. Comparison, exports, figures, report.
  progress.Begin("comparison");
  Compare(d);
  Constants(d);
  progress.End(std::to_string(d.comparison.size()) + " metrics compared");
  progress.Begin("exports");
  run::WriteExports(d, dir);
  progress.End(std::to_string(d.files.size()) + " files");
  progress.Begin("figures");
  MakeFigures(d, dir, progress);
  progress.End(d.figures_message.empty() ? std::to_string(d.figures_written.size()) + " figures"
                                         : "MISSING: " + d.figures_message);
  progress.Begin("report");
  run::WriteReport(d, dir, progress.timings());
  progress.End("report.html");
}

}  // namespace

void RunPipeline(const RunOptions& options, std::ostream& log) {
  if (options.drive_logs.empty()) throw Error("nav run needs --drive (see nav run --help)");
  if (options.calibration_logs.empty() && options.calibration_file.empty()) {
    throw Error(
        "nav run needs the circles recording (--calibration LOG) or a calibration written by an "
        "earlier run (--calibration-file calibration.cfg)");
  }
  const fs::path out = fs::path(options.out_dir);
  CheckReplaceable(out);
  const std::string temp = TempFolderFor(out);
  fs::create_directories(temp);
  RunData data;
  data.options = &options;
  Progress progress(log, options.verbosity, 10);
  try {
    RunStages(data, temp, progress);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);  // nothing half-written stays behind
    throw;
  }
  if (fs::exists(out)) fs::remove_all(out);
  fs::rename(temp, out);
  double total = 0.0;
  for (const Progress::Timing& t : progress.timings()) total += t.seconds;
  if (options.verbosity >= 0) {
    log << "\nDone in " << Seconds(total) << " s. Results in " << out.string() << "/:\n"
        << "  report.html          the report (open it in a browser)\n"
        << "  comparison.csv       closed-form vs optimised vs onboard on every metric\n"
        << "  calibration.cfg      the calibration, for nav run --calibration-file\n"
        << "  closed_form/         the closed-form series (docs/closed-form.md)\n"
        << "  optimised/           the optimised series, TUM and residuals\n"
        << "  trajectories.geojson GPS, closed-form and optimised tracks (WGS84)\n"
        << "  figures/             " << data.figures_written.size() << " PNG figures"
        << (data.figures_message.empty() ? "" : " (MISSING: " + data.figures_message + ")") << "\n";
  }
}

}  // namespace nav::cli
