#include "nav/sim/imu_model.h"

#include <cmath>

#include <Eigen/Geometry>

#include "nav/core/frames.h"
#include "nav/core/units.h"
#include "nav/sim/random_streams.h"

namespace nav::sim {

Eigen::Matrix3d MountRotation(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d SpecificForceAtImu(const MotionState& state, const Eigen::Vector3d& lever_arm_m,
                                   double gravity_mps2) {
  // f_ref = R^T (a_n + g_up); f_imu = f_ref + omega_dot x r + omega x (omega x r).
  const Eigen::Vector3d f_ref = state.vehicle_to_enu.transpose() *
                                (state.accel_enu_mps2 + Eigen::Vector3d(0.0, 0.0, gravity_mps2));
  const Eigen::Vector3d& w = state.omega_radps;
  return f_ref + state.omega_dot_radps2.cross(lever_arm_m) + w.cross(w.cross(lever_arm_m));
}

Eigen::Vector3d YawPitchRoll(const Eigen::Matrix3d& r) {
  // R = Rz(yaw) Ry(beta) Rx(roll): R20 = -sin(beta), pitch = -beta.
  const double beta = -std::asin(std::clamp(r(2, 0), -1.0, 1.0));
  return Eigen::Vector3d(std::atan2(r(1, 0), r(0, 0)), -beta, std::atan2(r(2, 1), r(2, 2)));
}

bool RealisticGyro(const ImuConfig& config) {
  return config.gyro_bias_instability_radps > 0.0 || config.gyro_z_scale_asymmetry != 0.0 ||
         config.gyro_z_g_sensitivity.squaredNorm() > 0.0;
}

ImuModel::ImuModel(const ImuConfig& config, bool errors, std::uint64_t seed, double declination_rad)
    : config_(config),
      errors_(errors),
      declination_rad_(declination_rad),
      mount_(MountRotation(config.mount_roll_rad, config.mount_pitch_rad, config.mount_yaw_rad)),
      lever_arm_(config.lever_arm_x_m, config.lever_arm_y_m, config.lever_arm_z_m),
      accel_rng_(MakeStream(seed, Stream::kAccelNoise)),
      gyro_rng_(MakeStream(seed, Stream::kGyroNoise)),
      walk_rng_(MakeStream(seed, Stream::kBiasWalk)),
      step_rng_(MakeStream(seed, Stream::kBiasSteps)),
      vibration_rng_(MakeStream(seed, Stream::kVibration)),
      onboard_rng_(MakeStream(seed, Stream::kOnboard)),
      instability_rng_(MakeStream(seed, Stream::kGyroInstability)) {
  std::mt19937_64 constants = MakeStream(seed, Stream::kImuConstants);
  for (int i = 0; i < 3; ++i) {
    accel_bias_[i] = config.accel_bias_sigma_mps2 * normal_(constants);
    gyro_bias_[i] = config.gyro_bias_sigma_radps * normal_(constants);
    accel_scale_[i] = config.accel_scale_sigma * normal_(constants);
    gyro_scale_[i] = config.gyro_scale_sigma * normal_(constants);
  }
  gyro_scale_.z() += config.gyro_z_scale_offset;
  onboard_error_ = Eigen::Vector3d(config.onboard_yaw_error_sigma_rad * normal_(onboard_rng_),
                                   config.onboard_tilt_error_sigma_rad * normal_(onboard_rng_),
                                   config.onboard_tilt_error_sigma_rad * normal_(onboard_rng_));
  realistic_gyro_ = errors_ && RealisticGyro(config);
  // The instability starts from its stationary distribution N(0, sigma_c^2).
  for (int i = 0; i < 3; ++i) {
    gyro_instability_[i] =
        config.gyro_bias_instability_radps * instability_normal_(instability_rng_);
  }
  if (!errors_) {
    gyro_instability_.setZero();
    accel_bias_.setZero();
    gyro_bias_.setZero();
    accel_scale_.setZero();
    gyro_scale_.setZero();
  }
}

void ImuModel::Evolve(double dt_s) {
  if (dt_s <= 0.0) return;
  // Random walk: b += q sqrt(dt) n.
  const double sqrt_dt = std::sqrt(dt_s);
  for (int i = 0; i < 3; ++i)
    accel_bias_[i] += config_.accel_bias_walk * sqrt_dt * normal_(walk_rng_);
  for (int i = 0; i < 3; ++i)
    gyro_bias_[i] += config_.gyro_bias_walk * sqrt_dt * normal_(walk_rng_);
  // Steps: a Poisson event in dt has probability rate * dt.
  if (uniform_(step_rng_) < config_.bias_step_rate_per_hour * dt_s / 3600.0) {
    for (int i = 0; i < 3; ++i) {
      accel_bias_[i] += config_.accel_bias_step_sigma_mps2 * normal_(step_rng_);
      gyro_bias_[i] += config_.gyro_bias_step_sigma_radps * normal_(step_rng_);
    }
  }
  // Bias instability: first-order Gauss-Markov, exact over any dt.
  if (config_.gyro_bias_instability_radps > 0.0) {
    const double rho_c = std::exp(-dt_s / config_.gyro_bias_instability_time_s);
    const double gain_c = config_.gyro_bias_instability_radps * std::sqrt(1.0 - rho_c * rho_c);
    for (int i = 0; i < 3; ++i) {
      gyro_instability_[i] =
          rho_c * gyro_instability_[i] + gain_c * instability_normal_(instability_rng_);
    }
  }
  // Onboard attitude errors: first-order Gauss-Markov.
  const double rho = std::exp(-dt_s / config_.onboard_error_time_s);
  const double gain = std::sqrt(1.0 - rho * rho);
  onboard_error_[0] =
      rho * onboard_error_[0] + config_.onboard_yaw_error_sigma_rad * gain * normal_(onboard_rng_);
  for (int i = 1; i < 3; ++i) {
    onboard_error_[i] = rho * onboard_error_[i] +
                        config_.onboard_tilt_error_sigma_rad * gain * normal_(onboard_rng_);
  }
}

double ImuModel::GyroZRateError(const Eigen::Vector3d& w_case,
                                const Eigen::Vector3d& f_case) const {
  return config_.gyro_z_scale_asymmetry * std::abs(w_case.z()) +
         config_.gyro_z_g_sensitivity.dot(f_case.head<2>());
}

ImuReading ImuModel::Sample(const MotionState& state, double dt_s) {
  const Eigen::Vector3d f_case =
      mount_.transpose() * SpecificForceAtImu(state, lever_arm_, config_.gravity_mps2);
  const Eigen::Vector3d w_case = mount_.transpose() * state.omega_radps;
  ImuReading reading;
  const Eigen::Matrix3d case_to_enu = state.vehicle_to_enu * mount_;
  const Eigen::Vector3d ypr = YawPitchRoll(case_to_enu);
  if (!errors_) {
    reading.accel_mps2 = f_case;
    reading.gyro_radps = w_case;
    reading.accel_bias_mps2.setZero();
    reading.gyro_bias_radps.setZero();
    reading.onboard.yaw_enu_rad =
        WrapAngle(ypr[0] + (config_.onboard_yaw_magnetic ? declination_rad_ : 0.0));
    reading.onboard.pitch_rad = ypr[1];
    reading.onboard.roll_rad = ypr[2];
    return reading;
  }
  Evolve(dt_s);
  const double rate = config_.rate_hz;
  const double accel_sigma = config_.accel_noise_density * std::sqrt(rate);
  const double gyro_sigma = config_.gyro_noise_density * std::sqrt(rate);
  Eigen::Vector3d accel_vib = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_vib = Eigen::Vector3d::Zero();
  const bool engine_on = state.t_s >= config_.engine_start_s;
  vibration_phase_ = std::fmod(
      vibration_phase_ + 2.0 * kPi *
                             (config_.vibration_frequency_hz +
                              config_.vibration_frequency_per_mps * std::abs(state.speed_mps)) *
                             dt_s,
      2.0 * kPi);
  for (int i = 0; i < 3; ++i) {
    const double noise = normal_(vibration_rng_);
    if (!engine_on) continue;
    const double axis_gain = i == 2 ? 2.0 : 1.0;
    accel_vib[i] =
        axis_gain * config_.vibration_accel_amplitude_mps2 * std::sin(vibration_phase_ + 0.9 * i) +
        config_.vibration_accel_noise_mps2 * noise;
    gyro_vib[i] =
        config_.vibration_gyro_amplitude_radps * std::sin(vibration_phase_ + 0.4 + 1.3 * i);
  }
  for (int i = 0; i < 3; ++i) {
    reading.accel_mps2[i] = (1.0 + accel_scale_[i]) * f_case[i] + accel_bias_[i] + accel_vib[i] +
                            accel_sigma * normal_(accel_rng_);
    reading.gyro_radps[i] = (1.0 + gyro_scale_[i]) * w_case[i] + gyro_bias_[i] + gyro_vib[i] +
                            gyro_sigma * normal_(gyro_rng_);
  }
  reading.accel_bias_mps2 = accel_bias_;
  reading.gyro_bias_radps = gyro_bias_;
  if (realistic_gyro_) {
    // Added after the plain model's sum, so that without it the readings keep their bits.
    reading.gyro_radps += gyro_instability_;
    reading.gyro_radps.z() += GyroZRateError(w_case, f_case);
    reading.gyro_bias_radps += gyro_instability_;
  }
  const double noise = config_.onboard_noise_rad;
  reading.onboard.yaw_enu_rad =
      WrapAngle(ypr[0] + (config_.onboard_yaw_magnetic ? declination_rad_ : 0.0) +
                onboard_error_[0] + noise * normal_(onboard_rng_));
  reading.onboard.pitch_rad = ypr[1] + onboard_error_[1] + noise * normal_(onboard_rng_);
  reading.onboard.roll_rad = ypr[2] + onboard_error_[2] + noise * normal_(onboard_rng_);
  return reading;
}

}  // namespace nav::sim
