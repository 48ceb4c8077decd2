// The constants one drive's chain learned that navigate another drive of the same car
// (calibration.cfg; docs/solvers/optimise.md, "Calibrate on one drive, navigate another"): taken
// from a solved joint smoother, and applied to the joint smoother of the next drive.
#pragma once

#include "nav/core/drive.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/mag_error_model.h"

namespace nav::pipeline {

// Constants one drive's chain learned that navigate another drive of the same car
// (calibration.cfg, nav run/compare/optimise --calibration-file; docs/solvers/optimise.md,
// "Calibrate on one drive, navigate another"): the joint smoother's globals, the means of its gyro
// z and forward accelerometer bias states, its magnetic heading density after the re-weighting and
// its gyro bias walk density (learned by the evidence: gyro_bias_walk.h).
// NaN: not given (the default stays). A constant more is one field here, one line in
// LearnedConstantsOf and ApplyLearnedConstants, and one in the file's key table.
struct LearnedConstants {
  double heading_offset_rad = kNaN;  // joint smoother: yaw = magnetic yaw + h
  double lever_arm_m = kNaN;         // x_c
  double mount_yaw_rad = kNaN;
  double lateral_accel_bias_mps2 = kNaN;
  double mount_pitch_rad = kNaN, mount_roll_rad = kNaN;
  double gyro_x_bias_radps = kNaN, gyro_y_bias_radps = kNaN;
  double gps_latency_s = kNaN;
  double mag_tilt_gain = kNaN;
  double gyro_z_bias_radps = kNaN;  // mean over the keyframes
  double accel_bias_mps2 = kNaN;    // mean over the keyframes
  double mag_heading_density_rad_per_sqrt_hz = kNaN;
  double gyro_z_scale = kNaN;                       // s: gyro z rate = (1 + s) omega_true
  double gyro_bias_walk_radps2_per_sqrt_hz = kNaN;  // the gyro z bias walk density solved with
  // The magnetometer error model (mag_error_model.h); sigma 0: off.
  double mag_error_white_sigma_rad = kNaN;
  double mag_error_sigma_rad = kNaN;
  double mag_error_tau_s = kNaN;
};
LearnedConstants LearnedConstantsOf(const solvers::JointSmootherResult& joint,
                                    const solvers::JointSmootherOptions& options);
// Whether the constants carry a magnetometer error model (sigma given, 0 = white), and that model.
bool CarriesMagErrorModel(const LearnedConstants& constants);
solvers::MagErrorModel MagErrorModelOf(const LearnedConstants& constants);
// Every given constant as the joint smoother's initial value (the bias states: as their prior's
// mean, the prior's sigma unchanged: a turn-on bias differs between drives), and the magnetic
// heading density raised to the given one where that is larger (without GPS nothing re-weights
// it). With gps_mode none the globals are then held (hold_globals: no GPS determines them).
void ApplyLearnedConstants(const LearnedConstants& constants,
                           solvers::JointSmootherOptions* options);

}  // namespace nav::pipeline
