#include "nav/pipeline/mag_heading_steps.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "nav/core/frames.h"
#include "nav/core/strings.h"
#include "nav/solvers/mag_error_learning.h"

namespace nav::pipeline {

double MagHeadingSigma(const solvers::JointSmootherOptions& options) {
  return solvers::SampleSigma(options.mag.heading_noise_density_rad_per_sqrt_hz,
                              options.mag.sample_interval_s, "magnetic heading noise density");
}

double MagHeadingWhitenedRms(const solvers::JointSmootherResult& joint,
                             const solvers::JointSmootherOptions& options) {
  return joint.mag_heading_scatter_rad / MagHeadingSigma(options);
}

namespace {

// The motion model p_{i+1} - p_i = T vbar (cos psi, sin psi) is symmetric under (v, psi) ->
// (-v, psi + pi); the accelerometers and the gyro tell the branches apart, but a solve started
// from a wrong magnetic heading can stay on the reversed one (ramirez-adr with ampomah-i's
// circles: 77 of 630 keyframes at down to -12 m/s). Each run of keyframes with v < 0 that reaches
// v < -min_speed_mps (faster than a car reverses) is moved to the other branch; returns how many
// keyframes were.
std::size_t FlipReversedRuns(solvers::JointSmootherResult* joint, double min_speed_mps) {
  std::vector<double>& v = joint->speed_mps;
  std::size_t flipped = 0;
  for (std::size_t begin = 0; begin < v.size();) {
    if (!(v[begin] < 0.0)) {
      ++begin;
      continue;
    }
    std::size_t end = begin;
    double slowest = 0.0;
    for (; end < v.size() && v[end] < 0.0; ++end) slowest = std::min(slowest, v[end]);
    if (slowest < -min_speed_mps) {
      for (std::size_t i = begin; i < end; ++i) {
        v[i] = -v[i];
        joint->yaw_enu_rad[i] = WrapAngle(joint->yaw_enu_rad[i] + M_PI);
      }
      flipped += end - begin;
    }
    begin = end;
  }
  return flipped;
}

// The joint smoother from `start`, and, when that solution reverses at speed, again from it with
// those runs on the forward branch (FlipReversedRuns); the solve of lower cost.
solvers::JointSmootherResult SolveForward(const solvers::JointSmootherInput& input,
                                          const solvers::JointSmootherOptions& options,
                                          const solvers::JointSmootherResult& start,
                                          std::size_t* flipped) {
  constexpr double kMaxReverseSpeedMps = 2.0;  // faster backwards than this: the wrong branch
  solvers::JointSmootherResult solved = SmoothDrive(input, options, start);
  solvers::JointSmootherResult forward_start = solved;
  const std::size_t count = FlipReversedRuns(&forward_start, kMaxReverseSpeedMps);
  if (count == 0) return solved;
  solvers::JointSmootherResult forward = SmoothDrive(input, options, forward_start);
  if (!(forward.summary.final_cost < solved.summary.final_cost)) return solved;
  *flipped += count;
  return forward;
}

// sigma_m for residuals of scatter s and lag-one correlation rho: s sqrt((1 + rho) / (1 - rho)),
// rho clamped to [0, 0.9] (at most 4.4 s). For AR(1) errors the mean of N residuals has the
// variance s^2 (1 + rho) / ((1 - rho) N): N independent factors of this sigma carry as much
// information about the heading as the correlated ones really do.
double CorrelatedSigma(double scatter_rad, double rho) {
  const double r = std::isfinite(rho) ? std::clamp(rho, 0.0, 0.9) : 0.0;
  return scatter_rad * std::sqrt((1.0 + r) / (1.0 - r));
}

// Relative change below 10 %: a refit that no longer moves the model.
bool Settled(double before, double after) { return std::fabs(after / before - 1.0) < 0.1; }

}  // namespace

// The magnetic heading re-weighting (OptimiseSettings::mag_reweight). When the whitened RMS
// s / sigma_m of the joint smoother's magnetic heading residuals is above the threshold, sigma_m
// := CorrelatedSigma(s, rho) (with mag_reweight_correlation, else s), i.e. q_m := sigma_m
// sqrt(dt_mag), never below the configured density, and the joint smoother is re-solved from
// the previous solution (SolveForward); again with the new s and rho until sigma_m changes by
// less than 10 % or after mag_reweight_passes re-solves. s is the RMS about the median of
// wrap(psi_i - psi_mag - h), measured against the GPS-aided heading: a fixed-point estimate of
// the magnetometer's noise. The yaw smoother, which has no GPS (the magnetometer is its only
// absolute heading), is re-solved with the final s as its sigma, not inflated.
void ReweightMagHeading(const OptimiseSettings& o, const solvers::YawSmootherInput& yaw_input,
                        OptimiseResult* r) {
  solvers::JointSmootherOptions& options = r->joint_options;
  OptimiseResult::MagReweight& w = r->mag_reweight;
  w.whitened_rms_before = MagHeadingWhitenedRms(r->joint, options);
  w.sigma_before_rad = MagHeadingSigma(options);
  w.whitened_rms_after = w.whitened_rms_before;
  w.sigma_after_rad = w.sigma_before_rad;
  if (!o.mag_reweight || r->joint.gps_factors == 0 ||
      !(w.whitened_rms_before > o.mag_reweight_threshold)) {
    return;
  }
  const double root_dt = std::sqrt(options.mag.sample_interval_s);
  for (; w.passes < o.mag_reweight_passes; ++w.passes) {
    const double rho = o.mag_reweight_correlation ? r->joint.mag_heading_lag1_correlation : 0.0;
    const double sigma =
        std::max(w.sigma_before_rad, CorrelatedSigma(r->joint.mag_heading_scatter_rad, rho));
    if (w.passes > 0 && std::fabs(sigma / w.sigma_after_rad - 1.0) < 0.1) break;
    options.mag.heading_noise_density_rad_per_sqrt_hz = sigma * root_dt;
    r->joint = SolveForward(r->JointInput(), options, r->joint, &w.flipped_keyframes);
    w.sigma_after_rad = sigma;
  }
  w.whitened_rms_after = MagHeadingWhitenedRms(r->joint, options);
  w.correlation = r->joint.mag_heading_lag1_correlation;
  r->yaw_options.mag_heading_noise_density_rad_per_sqrt_hz =
      std::max(r->yaw_options.mag_heading_noise_density_rad_per_sqrt_hz,
               r->joint.mag_heading_scatter_rad * root_dt);
  r->yaw = solvers::SmoothYaw(yaw_input, r->yaw_options);
  constexpr double kDeg = 180.0 / M_PI;
  std::string message =
      "magnetic heading factors down-weighted (the residuals' scatter against the GPS-aided "
      "heading; is the magnetometer calibration from this car and mounting?): joint smoother "
      "whitened RMS " +
      Fixed(w.whitened_rms_before, 1) + " at sigma " + Fixed(w.sigma_before_rad * kDeg, 2) +
      " deg per factor, " + Fixed(w.whitened_rms_after, 2) + " at sigma " +
      Fixed(w.sigma_after_rad * kDeg, 2) + " deg after " + std::to_string(w.passes) +
      " re-solve(s) (residual scatter " + Fixed(r->joint.mag_heading_scatter_rad * kDeg, 2) +
      " deg, lag-one correlation " + Fixed(w.correlation, 2) + "); yaw smoother sigma " +
      Fixed(solvers::SampleSigma(r->yaw_options.mag_heading_noise_density_rad_per_sqrt_hz,
                                 r->yaw_options.mag_sample_interval_s,
                                 "magnetic heading noise density") *
                kDeg,
            2) +
      " deg";
  if (w.flipped_keyframes > 0) {
    message += "; " + std::to_string(w.flipped_keyframes) +
               " keyframes solved as driving backwards at speed moved to the forward branch";
  }
  r->warnings.push_back({"mag-heading-reweighted", message});
}

// The magnetometer error model (OptimiseSettings::mag_error_model auto): the fit of the joint
// smoother's GPS-aided magnetic heading residuals, or without GPS the fit of the magnetometer
// against the integrated gyro, applied only when its disturbance sigma is above
// mag_error_min_ratio times the white factor sigma (solvers::MagErrorModelNeeded). The yaw
// smoother, whose estimate uses no GPS, takes the same model. The joint smoother is re-solved
// (warm-started) with the model and refitted from its new residuals until sigma_d and tau settle
// within 10 % or after mag_error_passes solves; a warning "mag-error-model" gives the models.
void LearnMagErrorModel(const OptimiseSettings& o, const solvers::YawSmootherInput& yaw_input,
                        OptimiseResult* r) {
  // The white factors' fit against the GPS-aided heading, as the re-weighting reports it.
  OptimiseResult::MagReweight& w = r->mag_reweight;
  w.whitened_rms_before = w.whitened_rms_after = MagHeadingWhitenedRms(r->joint, r->joint_options);
  w.sigma_before_rad = w.sigma_after_rad = MagHeadingSigma(r->joint_options);
  w.correlation = r->joint.mag_heading_lag1_correlation;
  OptimiseResult::MagErrorLearned& m = r->mag_error;
  m.gyro_fit =
      solvers::FitMagErrorFromGyro(yaw_input.time_s, yaw_input.gyro_z_radps,
                                   yaw_input.mag_yaw_enu_rad, r->keyframe_stride, o.mag_error_fit);
  solvers::JointSmootherOptions& options = r->joint_options;
  const bool gps = r->joint.gps_factors > 0;
  // Without GPS the yaw smoother takes the gyro's fit; with GPS it takes the joint smoother's
  // GPS-aided model below (the gyro's structure also holds the gyro's own scale error, which on
  // circles it mistakes for a magnetic disturbance).
  const double yaw_sigma =
      solvers::MagFactorSigma({}, r->yaw_options.mag_heading_noise_density_rad_per_sqrt_hz,
                              r->yaw_options.mag_sample_interval_s);
  if (!gps && solvers::MagErrorModelNeeded(m.gyro_fit, yaw_sigma, o.mag_error_min_ratio)) {
    r->yaw_options.mag_error = m.gyro_fit.Model();
    r->yaw = solvers::SmoothYaw(yaw_input, r->yaw_options);
  }
  m.source = gps ? "gps" : "gyro";
  solvers::MagErrorFit fit =
      gps ? solvers::FitMagErrorFromJoint(r->joint, options, o.mag_error_fit) : m.gyro_fit;
  m.joint_fit = fit;
  if (!solvers::MagErrorModelNeeded(fit, MagHeadingSigma(options), o.mag_error_min_ratio)) return;
  std::size_t flipped = 0;
  while (m.passes < o.mag_error_passes) {
    options.mag.error = fit.Model();
    r->joint = SolveForward(r->JointInput(), options, r->joint, &flipped);
    ++m.passes;
    m.joint_fit = fit;
    if (!gps) break;
    const solvers::MagErrorFit next =
        solvers::FitMagErrorFromJoint(r->joint, options, o.mag_error_fit);
    if (!next.ok() || (Settled(fit.sigma_rad, next.sigma_rad) && Settled(fit.tau_s, next.tau_s))) {
      break;
    }
    fit = next;
  }
  if (gps) {
    r->yaw_options.mag_error = options.mag.error;
    r->yaw = solvers::SmoothYaw(yaw_input, r->yaw_options);
  }
  std::string message = "magnetometer error model learned from the " +
                        std::string(gps ? "GPS-aided heading" : "integrated gyro") +
                        ": joint smoother " + options.mag.error.Brief() + " after " +
                        std::to_string(m.passes) + " solve(s); yaw smoother " +
                        r->yaw_options.mag_error.Brief();
  if (flipped > 0) {
    message += "; " + std::to_string(flipped) +
               " keyframes solved as driving backwards at speed moved to the forward branch";
  }
  r->warnings.push_back({"mag-error-model", message});
}

}  // namespace nav::pipeline
