// Ground-truth files written next to a simulated drive (docs/simulator.md describes the columns).
//
// truth.csv: '#' lines with the constants (key = value), then a header line and one row per IMU
// sample: time_ns, t_s (from the first sample), east_m, north_m, up_m (rotation centre, ENU about
// the origin), vel_east_mps, vel_north_mps, vel_up_mps, yaw_enu_rad, pitch_rad, roll_rad,
// speed_mps (signed forward), forward_accel_mps2, omega_x/y/z_radps (vehicle frame),
// omega_dot_z_radps2, accel_bias_x/y/z_mps2 and gyro_bias_x/y/z_radps (in the Drive's axes: the
// case, FLU), mag_disturbance_x/y/z_tesla. truth.tum: "t x y z qx qy qz qw" per IMU sample (TUM
// RGB-D format, as evo reads it): Unix time in seconds, the rotation centre in ENU metres, the
// vehicle-to-ENU rotation as a unit quaternion. truth_gps.csv: time_ns, true_east_m, true_north_m,
// true_up_m (at time - latency), error_east_m, error_north_m, error_up_m, outlier (0/1), per
// emitted fix.
#pragma once

#include <cstddef>
#include <string>

#include "nav/sim/simulator.h"

namespace nav::sim {

// `every` > 1 writes every every-th IMU sample only (the first included), to keep files small.
void WriteTruthCsv(const std::string& path, const Truth& truth, std::size_t every = 1);
void WriteTruthTum(const std::string& path, const Truth& truth, std::size_t every = 1);
void WriteGpsTruthCsv(const std::string& path, const Truth& truth);

// Reads a truth.csv back: the constants (seed, origin, lever_arm_m, mount_*_deg, hard_iron_tesla,
// soft_iron, earth_field_enu_tesla, declination_deg, gravity_mps2, gps_latency_s, imu_rate_hz)
// and per row time_ns, east/north/up_m, yaw_enu_rad, pitch_rad, roll_rad, speed_mps,
// accel_bias_x/y/z_mps2, gyro_bias_x/y/z_radps and, when present, mag_disturbance_x/y/z_tesla
// (zero when absent; other columns are ignored; truth.gps stays
// empty; mount is rebuilt from the mount angles with MountRotation). Throws nav::Error naming the
// file and line on a malformed constant or row.
Truth ReadTruthCsv(const std::string& path);

}  // namespace nav::sim
