#include "nav/pipeline/learned_constants.h"

#include <algorithm>
#include <cmath>

#include "nav/signal/signal.h"

namespace nav::pipeline {

namespace {

// target := value when value is given (finite).
void SetIfGiven(double value, double* target) {
  if (std::isfinite(value)) *target = value;
}

}  // namespace

bool CarriesMagErrorModel(const LearnedConstants& c) {
  return std::isfinite(c.mag_error_sigma_rad);
}

solvers::MagErrorModel MagErrorModelOf(const LearnedConstants& c) {
  solvers::MagErrorModel model;  // off (white) unless the carried one has a disturbance
  if (c.mag_error_sigma_rad > 0.0 && std::isfinite(c.mag_error_tau_s)) {
    model.sigma_rad = c.mag_error_sigma_rad;
    model.tau_s = c.mag_error_tau_s;
    model.white_sigma_rad = c.mag_error_white_sigma_rad;
  }
  return model;
}

LearnedConstants LearnedConstantsOf(const solvers::JointSmootherResult& joint,
                                    const solvers::JointSmootherOptions& options) {
  LearnedConstants c;
  c.heading_offset_rad = joint.Global(solvers::JointGlobal::kHeadingOffset);
  c.lever_arm_m = joint.Global(solvers::JointGlobal::kLeverArm);
  c.mount_yaw_rad = joint.Global(solvers::JointGlobal::kMountYaw);
  c.lateral_accel_bias_mps2 = joint.Global(solvers::JointGlobal::kLateralAccelBias);
  c.mount_pitch_rad = joint.Global(solvers::JointGlobal::kMountPitch);
  c.mount_roll_rad = joint.Global(solvers::JointGlobal::kMountRoll);
  c.gyro_x_bias_radps = joint.Global(solvers::JointGlobal::kGyroXBias);
  c.gyro_y_bias_radps = joint.Global(solvers::JointGlobal::kGyroYBias);
  c.gps_latency_s = joint.Global(solvers::JointGlobal::kGpsLatency);
  c.mag_tilt_gain = joint.Global(solvers::JointGlobal::kMagTiltGain);
  c.gyro_z_bias_radps = signal::Mean(joint.gyro_bias_radps);
  c.accel_bias_mps2 = signal::Mean(joint.accel_bias_mps2);
  c.mag_heading_density_rad_per_sqrt_hz = options.mag.heading_noise_density_rad_per_sqrt_hz;
  c.gyro_bias_walk_radps2_per_sqrt_hz = options.imu.gyro_bias_walk_radps2_per_sqrt_hz;
  if (options.globals.estimate_gyro_scale)
    c.gyro_z_scale = joint.Global(solvers::JointGlobal::kGyroZScale);
  c.mag_error_white_sigma_rad = joint.mag_error.white_sigma_rad;
  c.mag_error_sigma_rad = joint.mag_error.sigma_rad;
  c.mag_error_tau_s = joint.mag_error.tau_s;
  return c;
}

void ApplyLearnedConstants(const LearnedConstants& c, solvers::JointSmootherOptions* options) {
  SetIfGiven(c.heading_offset_rad, &options->globals.heading_offset_initial_rad);
  SetIfGiven(c.lever_arm_m, &options->globals.lever_arm_initial_m);
  SetIfGiven(c.mount_yaw_rad, &options->globals.mount_yaw_initial_rad);
  SetIfGiven(c.lateral_accel_bias_mps2, &options->globals.lateral_bias_initial_mps2);
  SetIfGiven(c.mount_pitch_rad, &options->globals.mount_tilt_initial_rad.x());
  SetIfGiven(c.mount_roll_rad, &options->globals.mount_tilt_initial_rad.y());
  SetIfGiven(c.gyro_x_bias_radps, &options->globals.tilt_gyro_bias_initial_radps.x());
  SetIfGiven(c.gyro_y_bias_radps, &options->globals.tilt_gyro_bias_initial_radps.y());
  SetIfGiven(c.gps_latency_s, &options->gps.latency_s);
  SetIfGiven(c.mag_tilt_gain, &options->mag.tilt_gain_initial);
  SetIfGiven(c.gyro_z_bias_radps, &options->imu.gyro_bias_prior_mean_radps);
  SetIfGiven(c.accel_bias_mps2, &options->imu.accel_bias_prior_mean_mps2);
  SetIfGiven(c.gyro_z_scale, &options->globals.gyro_scale_initial);
  SetIfGiven(c.gyro_bias_walk_radps2_per_sqrt_hz, &options->imu.gyro_bias_walk_radps2_per_sqrt_hz);
  if (CarriesMagErrorModel(c)) options->mag.error = MagErrorModelOf(c);
  if (std::isfinite(c.mag_heading_density_rad_per_sqrt_hz)) {
    options->mag.heading_noise_density_rad_per_sqrt_hz = std::max(
        options->mag.heading_noise_density_rad_per_sqrt_hz, c.mag_heading_density_rad_per_sqrt_hz);
  }
  if (options->solve.gps_mode == solvers::GpsMode::kNone) {
    options->solve.hold_globals = true;
    options->gps.estimate_delay = false;
  }
}

}  // namespace nav::pipeline
