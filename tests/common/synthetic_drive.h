// Synthetic drives with known answers for the closed-form and metrics tests: a car follows
// segments of constant forward acceleration and yaw rate; the IMU (vehicle frame) sees them with
// chosen biases, noise and magnetometer distortion, and a 1 Hz GPS sees the positions.
// Deterministic given the seed. Header-only so any test folder can include it.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "nav/core/drive.h"
#include "nav/core/time.h"
#include "nav/core/units.h"

namespace nav::testing {

struct Segment {
  double duration_s = 0.0;
  double accel_mps2 = 0.0;      // forward acceleration
  double yaw_rate_radps = 0.0;  // left positive
};

struct SyntheticOptions {
  double imu_rate_hz = 40.0;
  double gps_rate_hz = 1.0;
  double initial_yaw_rad = 0.0;
  double initial_speed_mps = 0.0;
  double accel_x_bias_mps2 = 0.0;
  double gyro_z_bias_radps = 0.0;
  double accel_noise_mps2 = 0.0;  // per-sample sigma
  double gyro_noise_radps = 0.0;
  double mag_noise_tesla = 0.0;
  double gps_noise_m = 0.0;
  double x_c_m = 0.0;                     // IMU ahead of the centre of mass
  double horizontal_field_tesla = 20e-6;  // earth's horizontal field, pointing north
  Eigen::Matrix2d soft_iron = Eigen::Matrix2d::Identity();  // m_measured = A m + h
  Eigen::Vector2d hard_iron = Eigen::Vector2d::Zero();
  bool with_mag = true;
  bool with_gps = true;
  bool with_onboard = true;
  unsigned seed = 7;
  TimeNs t0_ns = 1'700'000'000LL * kNanosPerSecond;
  double utm_origin_east_m = 327000.0, utm_origin_north_m = 4689000.0;
};

struct SyntheticTruth {
  std::vector<double> t_s, yaw_rad, speed_mps, east_m, north_m;  // at the IMU times
};

struct SyntheticDrive {
  Drive drive;
  SyntheticTruth truth;
};

inline SyntheticDrive MakeSyntheticDrive(const std::vector<Segment>& segments,
                                         const SyntheticOptions& o) {
  SyntheticDrive out;
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const double dt = 1.0 / o.imu_rate_hz;
  double total = 0.0;
  for (const Segment& s : segments) total += s.duration_s;
  const std::size_t n = static_cast<std::size_t>(std::floor(total * o.imu_rate_hz)) + 1;
  out.drive.imu.samples.reserve(n);
  double yaw = o.initial_yaw_rad, v = o.initial_speed_mps, e = 0.0, nn = 0.0;
  std::size_t seg = 0;
  double seg_end = segments.empty() ? 0.0 : segments[0].duration_s;
  double next_gps = 0.0;
  double prev_omega = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    while (seg + 1 < segments.size() && t >= seg_end - 1e-12) seg_end += segments[++seg].duration_s;
    const Segment& s = segments[seg];
    const double a = (v <= 0.0 && s.accel_mps2 < 0.0) ? 0.0 : s.accel_mps2;
    const double omega = s.yaw_rate_radps;
    const double omega_dot = k == 0 ? 0.0 : (omega - prev_omega) / dt;
    prev_omega = omega;
    out.truth.t_s.push_back(t);
    out.truth.yaw_rad.push_back(yaw);
    out.truth.speed_mps.push_back(v);
    out.truth.east_m.push_back(e);
    out.truth.north_m.push_back(nn);
    ImuSample sample;
    sample.time_ns = o.t0_ns + SecondsToNanos(t);
    // x_obs = Xdd - omega^2 x_c;  y_obs = omega Xdot + omegadot x_c (no side slip).
    sample.accel_mps2 = Eigen::Vector3d(
        a - omega * omega * o.x_c_m + o.accel_x_bias_mps2 + o.accel_noise_mps2 * unit(rng),
        omega * v + omega_dot * o.x_c_m + o.accel_noise_mps2 * unit(rng),
        kStandardGravityMps2 + o.accel_noise_mps2 * unit(rng));
    sample.gyro_radps =
        Eigen::Vector3d(o.gyro_noise_radps * unit(rng), o.gyro_noise_radps * unit(rng),
                        omega + o.gyro_z_bias_radps + o.gyro_noise_radps * unit(rng));
    if (o.with_mag) {
      // North field in the vehicle frame: (B sin yaw, B cos yaw); distorted as A m + h.
      const Eigen::Vector2d m(o.horizontal_field_tesla * std::sin(yaw),
                              o.horizontal_field_tesla * std::cos(yaw));
      const Eigen::Vector2d d = o.soft_iron * m + o.hard_iron;
      sample.mag_tesla = Eigen::Vector3d(d.x() + o.mag_noise_tesla * unit(rng),
                                         d.y() + o.mag_noise_tesla * unit(rng), -40e-6);
    }
    if (o.with_onboard) {
      sample.onboard.yaw_enu_rad = std::remainder(yaw, 2.0 * kPi);
      sample.onboard.pitch_rad = 0.0;
      sample.onboard.roll_rad = 0.0;
    }
    out.drive.imu.samples.push_back(sample);
    if (o.with_gps && t >= next_gps - 1e-9) {
      GpsFix fix;
      fix.time_ns = sample.time_ns;
      fix.utm_easting_m = o.utm_origin_east_m + e + o.gps_noise_m * unit(rng);
      fix.utm_northing_m = o.utm_origin_north_m + nn + o.gps_noise_m * unit(rng);
      fix.utm_zone = 19;
      fix.fix_quality = 1;
      out.drive.gps.fixes.push_back(fix);
      next_gps += 1.0 / o.gps_rate_hz;
    }
    // Exact integration of the segment's constant a and omega over dt (midpoint for position).
    const double v_next = std::max(0.0, v + a * dt);
    const double yaw_mid = yaw + 0.5 * omega * dt;
    e += 0.5 * (v + v_next) * std::cos(yaw_mid) * dt;
    nn += 0.5 * (v + v_next) * std::sin(yaw_mid) * dt;
    v = v_next;
    yaw += omega * dt;
  }
  out.drive.metadata.format = "synthetic";
  return out;
}

// Circles for calibration: a slow car turning at a constant rate.
inline SyntheticDrive MakeCircles(const SyntheticOptions& o, double duration_s = 180.0,
                                  double yaw_rate_radps = 0.25) {
  SyntheticOptions circles = o;
  circles.initial_speed_mps = 3.0;
  return MakeSyntheticDrive({{duration_s, 0.0, yaw_rate_radps}}, circles);
}

// A city drive of about `minutes`: start at rest, then repeat accelerate / cruise / turn / brake /
// stop (10 s) blocks with left and right turns.
inline std::vector<Segment> CityDrive(double minutes) {
  std::vector<Segment> segments = {{10.0, 0.0, 0.0}};
  double total = 10.0;
  int block = 0;
  while (total < minutes * 60.0) {
    const double turn = (block % 3 == 2 ? -1.0 : 1.0) * (kPi / 2.0) / 6.0;  // 90 deg in 6 s
    const std::vector<Segment> b = {{5.0, 2.0, 0.0},  {20.0, 0.0, 0.0}, {6.0, 0.0, turn},
                                    {15.0, 0.0, 0.0}, {5.0, -2.0, 0.0}, {10.0, 0.0, 0.0}};
    for (const Segment& s : b) {
      segments.push_back(s);
      total += s.duration_s;
    }
    ++block;
  }
  return segments;
}

}  // namespace nav::testing
