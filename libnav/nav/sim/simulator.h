// The simulator: SimulationConfig + Route -> a Drive (what a loader would produce from a
// forward-mounted VN-100 and a GPS puck: vehicle-frame FLU vectors in SI units, mag in tesla)
// and its ground truth. Deterministic for a seed (random_streams.h). docs/simulator.md has the
// models, parameters and the truth file's columns.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "nav/core/drive.h"
#include "nav/sim/route.h"
#include "nav/sim/sim_config.h"

namespace nav::sim {

// The true state at one IMU sample.
struct TruthSample {
  TimeNs time_ns = 0;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();  // rotation centre, ENU about origin
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();
  double yaw_enu_rad = 0.0;         // vehicle x axis from east, counter-clockwise, wrapped
  double pitch_rad = 0.0;           // nose up
  double roll_rad = 0.0;            // right side down
  double speed_mps = 0.0;           // signed forward speed
  double forward_accel_mps2 = 0.0;  // its derivative
  Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();  // vehicle frame body rates
  Eigen::Vector3d omega_dot_radps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();  // in the Drive's (case FLU) axes
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d mag_disturbance_tesla = Eigen::Vector3d::Zero();  // bursts + anomaly
  // Heading error of the local magnetic anomaly: a magnetic heading reads yaw + this [rad]
  // (MagnetometerConfig::anomaly_*; not in the truth files, whose disturbance columns hold it).
  double mag_anomaly_rad = 0.0;
};

// The truth behind one emitted GPS fix.
struct GpsTruth {
  TimeNs time_ns = 0;
  Eigen::Vector3d true_enu_m = Eigen::Vector3d::Zero();   // at time - latency
  Eigen::Vector3d error_enu_m = Eigen::Vector3d::Zero();  // measured - true
  bool outlier = false;
};

// Constants of the simulated car and sensors.
struct TruthConstants {
  std::uint64_t seed = 0;
  double origin_latitude_deg = 0.0;
  double origin_longitude_deg = 0.0;
  double origin_altitude_m = 0.0;
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();  // IMU from the rotation centre (x_c, ..)
  double mount_roll_rad = 0.0;
  double mount_pitch_rad = 0.0;
  double mount_yaw_rad = 0.0;
  Eigen::Matrix3d mount = Eigen::Matrix3d::Identity();    // case axes -> vehicle axes
  Eigen::Vector3d accel_scale = Eigen::Vector3d::Zero();  // reading = (1 + s) * true + ...
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero();
  Eigen::Vector3d hard_iron_tesla = Eigen::Vector3d::Zero();  // of this recording (extra included)
  Eigen::Matrix3d soft_iron = Eigen::Matrix3d::Identity();
  Eigen::Vector3d earth_field_enu_tesla = Eigen::Vector3d::Zero();
  double declination_rad = 0.0;
  double gravity_mps2 = 0.0;
  double gps_latency_s = 0.0;
  double imu_rate_hz = 0.0;
};

struct Truth {
  TruthConstants constants;
  std::vector<TruthSample> samples;  // one per IMU sample, same times
  std::vector<GpsTruth> gps;         // one per emitted fix, same times
};

struct SimulatedDrive {
  Drive drive;
  Truth truth;
};

SimulatedDrive Simulate(const SimulationConfig& config, const Route& route);

}  // namespace nav::sim
