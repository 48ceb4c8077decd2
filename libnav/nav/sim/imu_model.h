// The IMU: ideal specific force and angular rate at the sensor, then the VN-100-like errors.
//
// Ideal (vehicle frame, IMU at lever arm r from the rotation centre):
//   f_ref = R_nb^T (a_n + [0, 0, g])                    specific force at the rotation centre
//   f_imu = f_ref + omega_dot x r + omega x (omega x r)  (planar, r = [x_c, 0, 0], no lateral slip:
//           f_x = Xdd - omega^2 x_c,  f_y = omega Xd + omega_dot x_c)
//   omega_imu = omega
// The sensor case is rotated from the vehicle by M = Rz(yaw_m) Ry(-pitch_m) Rx(roll_m), and the
// Drive stores the case readings in FLU axes: f_case = M^T f_imu, w_case = M^T omega.
// Errors, per axis, sample k at rate f_s (dt = 1/f_s):
//   y = (1 + s) y_case + b_k + vib_k + sigma_d n_k,  sigma_d = density * sqrt(f_s)
//   b_{k+1} = b_k + q sqrt(dt) n + (Poisson steps, N(0, sigma_step^2))
//   vib_k = A sin(phase_k) + sigma_v n (accel; gyro without the noise term), while the engine runs,
//   phase_{k+1} = phase_k + 2 pi (f_idle + f_v |u|) dt.
// A realistic MEMS gyro (off by default; RealisticGyro): the bias gains a Gauss-Markov part
//   c_{k+1} = rho c_k + sigma_c sqrt(1 - rho^2) n,  rho = exp(-dt / tau_c)
// and the z reading gains a |w_z| (scale asymmetry) + k_x f_x + k_y f_y (g-sensitivity, f the
// case's specific force).
// Onboard attitude: Euler angles of the case (R_nb M) + Gauss-Markov errors
// e_{k+1} = rho e_k + sigma sqrt(1 - rho^2) n (rho = exp(-dt/tau)) + white noise; with a magnetic
// yaw reference the reported yaw is yaw + declination.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "nav/core/drive.h"
#include "nav/sim/motion.h"
#include "nav/sim/sim_config.h"

namespace nav::sim {

// M: case axes -> vehicle axes.
Eigen::Matrix3d MountRotation(double roll_rad, double pitch_rad, double yaw_rad);

// Ideal specific force at the IMU (vehicle frame) [m/s^2].
Eigen::Vector3d SpecificForceAtImu(const MotionState& state, const Eigen::Vector3d& lever_arm_m,
                                   double gravity_mps2);

// Yaw (ENU), pitch (nose up) and roll (right side down) of a rotation R = Rz Ry(-pitch) Rx(roll).
Eigen::Vector3d YawPitchRoll(const Eigen::Matrix3d& rotation);

struct ImuReading {
  Eigen::Vector3d accel_mps2;
  Eigen::Vector3d gyro_radps;
  OnboardAttitude onboard;
  Eigen::Vector3d accel_bias_mps2;  // the bias in this reading (case FLU axes)
  Eigen::Vector3d gyro_bias_radps;  // turn-on + walk + steps + instability
};

// Whether `config` asks for any of the realistic MEMS gyro's errors.
bool RealisticGyro(const ImuConfig& config);

class ImuModel {
 public:
  ImuModel(const ImuConfig& config, bool errors, std::uint64_t seed, double declination_rad);

  // The reading for `state`; dt is the time since the previous reading (0 for the first).
  ImuReading Sample(const MotionState& state, double dt_s);

  const Eigen::Matrix3d& mount() const { return mount_; }
  const Eigen::Vector3d& lever_arm_m() const { return lever_arm_; }
  const Eigen::Vector3d& accel_scale() const { return accel_scale_; }
  const Eigen::Vector3d& gyro_scale() const { return gyro_scale_; }

 private:
  void Evolve(double dt_s);
  // The realistic gyro's rate-dependent error on the z axis [rad/s].
  double GyroZRateError(const Eigen::Vector3d& w_case, const Eigen::Vector3d& f_case) const;

  ImuConfig config_;
  bool errors_;
  double declination_rad_;
  Eigen::Matrix3d mount_;
  Eigen::Vector3d lever_arm_;
  Eigen::Vector3d accel_scale_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_scale_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_instability_ = Eigen::Vector3d::Zero();  // Gauss-Markov bias [rad/s]
  bool realistic_gyro_ = false;
  Eigen::Vector3d onboard_error_ = Eigen::Vector3d::Zero();  // yaw, pitch, roll
  double vibration_phase_ = 0.0;
  std::mt19937_64 accel_rng_, gyro_rng_, walk_rng_, step_rng_, vibration_rng_, onboard_rng_,
      instability_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  // Its own distribution: a shared one caches a draw across engines, which would move the other
  // streams' numbers.
  std::normal_distribution<double> instability_normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace nav::sim
