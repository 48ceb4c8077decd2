// Physics of the simulator checked against the models' own equations: the ideal IMU integrates
// back to the truth, the ideal magnetometer calibrates to a constant magnitude, the lever-arm
// terms match the closed form on a circle.
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "nav/core/units.h"
#include "nav/sim/imu_model.h"
#include "nav/sim/simulator.h"
#include "sim_test_support.h"

namespace nav::sim {
namespace {

Eigen::Matrix3d Attitude(const TruthSample& s) {
  return (Eigen::AngleAxisd(s.yaw_enu_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-s.pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(s.roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

struct DeadReckoning {
  double max_position_error_m = 0.0;
  double max_yaw_error_rad = 0.0;
  double final_position_error_m = 0.0;
};

// Strapdown integration of the ideal IMU at the IMU point (second order: trapezoidal velocity,
// position with the linear-acceleration term). With `use_gyro_yaw` the yaw comes from the
// integrated gyro (planar roads), else the attitude is the truth's.
DeadReckoning Integrate(const SimulatedDrive& sim, bool use_gyro_yaw) {
  const Truth& truth = sim.truth;
  const auto& imu = sim.drive.imu.samples;
  const Eigen::Matrix3d mount = truth.constants.mount;
  const Eigen::Vector3d r = truth.constants.lever_arm_m;
  const Eigen::Vector3d gravity(0.0, 0.0, -truth.constants.gravity_mps2);
  auto imu_point = [&](std::size_t k) {
    return Eigen::Vector3d(truth.samples[k].position_enu_m + Attitude(truth.samples[k]) * r);
  };
  auto imu_velocity = [&](std::size_t k) {
    const TruthSample& s = truth.samples[k];
    return Eigen::Vector3d(s.velocity_enu_mps + Attitude(s) * s.omega_radps.cross(r));
  };
  double yaw = truth.samples[0].yaw_enu_rad;
  auto rotation = [&](std::size_t k) {
    if (!use_gyro_yaw) return Attitude(truth.samples[k]);
    return Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  };
  Eigen::Vector3d p = imu_point(0);
  Eigen::Vector3d v = imu_velocity(0);
  Eigen::Vector3d a_prev = rotation(0) * (mount * imu[0].accel_mps2) + gravity;
  DeadReckoning result;
  for (std::size_t k = 1; k < imu.size(); ++k) {
    const double dt = NanosToSeconds(imu[k].time_ns - imu[k - 1].time_ns);
    yaw += 0.5 * dt * (mount * imu[k - 1].gyro_radps + mount * imu[k].gyro_radps).z();
    const Eigen::Vector3d a = rotation(k) * (mount * imu[k].accel_mps2) + gravity;
    p += dt * v + dt * dt * (2.0 * a_prev + a) / 6.0;
    v += 0.5 * dt * (a_prev + a);
    a_prev = a;
    const double error = (p - imu_point(k)).norm();
    result.max_position_error_m = std::max(result.max_position_error_m, error);
    result.final_position_error_m = error;
    result.max_yaw_error_rad =
        std::max(result.max_yaw_error_rad, std::abs(WrapAngle(yaw - truth.samples[k].yaw_enu_rad)));
  }
  return result;
}

TEST(SimulatorPhysics, IdealImuDeadReckonsTheTruthOnAPlanarDrive) {
  // GIVEN ten minutes of a mixed route at 40 Hz, ideal IMU with lever arm and mounting angles.
  SimulationConfig config = testing::IdealConfig();
  config.duration_s = 600.0;
  const Route route = ParseRouteText(std::string(testing::kMixedRoute) + "laps 3\n", "x", 13.0);
  // WHEN the IMU is integrated with gyro yaw and a second-order integrator
  const SimulatedDrive sim = Simulate(config, route);
  ASSERT_EQ(sim.drive.imu.size(), 24001u);
  ASSERT_GT(std::abs(sim.truth.samples.back().position_enu_m.norm()), 1.0);
  const DeadReckoning result = Integrate(sim, /*use_gyro_yaw=*/true);
  // THEN it stays on the truth within 0.1 m for 10 minutes, and the yaw error is the trapezoid
  // rule's own: |integral error| <= dt^2/12 |omega_dot(t) - omega_dot(0)| (+ rounding).
  EXPECT_LT(result.max_position_error_m, 0.1);
  double max_omega_dot = 0.0;
  for (const TruthSample& s : sim.truth.samples) {
    max_omega_dot = std::max(max_omega_dot, std::abs(s.omega_dot_radps2.z()));
  }
  const double dt = 1.0 / config.imu.rate_hz;
  EXPECT_LT(result.max_yaw_error_rad, dt * dt / 12.0 * 2.0 * max_omega_dot * 1.05 + 1e-9);
  RecordProperty("max_position_error_m", std::to_string(result.max_position_error_m));
  std::printf("dead reckoning over 600 s: max position error %.4f m, final %.4f m\n",
              result.max_position_error_m, result.final_position_error_m);
}

TEST(SimulatorPhysics, IdealImuDeadReckonsTheTruthOnHillsWithBankedRoads) {
  SimulationConfig config = testing::IdealConfig();
  config.duration_s = 600.0;
  config.motion.road_pitch_amplitude_rad = 2.0 * kDegToRad;
  config.motion.road_bank_amplitude_rad = 1.5 * kDegToRad;
  const Route route = ParseRouteText(std::string(testing::kMixedRoute) + "laps 3\n", "x", 13.0);
  const SimulatedDrive sim = Simulate(config, route);
  double max_up = 0.0;
  for (const TruthSample& s : sim.truth.samples)
    max_up = std::max(max_up, std::abs(s.position_enu_m.z()));
  ASSERT_GT(max_up, 2.0) << "the road should climb";
  const DeadReckoning result = Integrate(sim, /*use_gyro_yaw=*/false);
  EXPECT_LT(result.max_position_error_m, 0.1);
}

TEST(SimulatorPhysics, GyroIsTheDerivativeOfTheTruthAttitude) {
  // The body rates must match R^T dR/dt of the truth attitude (central differences).
  SimulationConfig config = testing::IdealConfig();
  config.motion.road_pitch_amplitude_rad = 2.0 * kDegToRad;
  config.motion.road_bank_amplitude_rad = 1.5 * kDegToRad;
  config.imu.rate_hz = 200.0;
  config.duration_s = 200.0;
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  const auto& t = sim.truth.samples;
  double max_error = 0.0;
  for (std::size_t k = 1; k + 1 < t.size(); ++k) {
    const double dt = NanosToSeconds(t[k + 1].time_ns - t[k - 1].time_ns);
    const Eigen::Matrix3d skew =
        Attitude(t[k]).transpose() * (Attitude(t[k + 1]) - Attitude(t[k - 1])) / dt;
    const Eigen::Vector3d omega(skew(2, 1), skew(0, 2), skew(1, 0));
    max_error = std::max(max_error, (omega - t[k].omega_radps).norm());
  }
  EXPECT_LT(max_error, 1e-4);
}

TEST(SimulatorPhysics, LeverArmTermsMatchTheFormulaOnACircle) {
  // GIVEN donuts of radius 8 m at 3 m/s, IMU 0.3 m ahead of the rotation centre, no mounting
  // rotation, ideal sensors.
  SimulationConfig config = testing::IdealConfig();
  config.imu.mount_roll_rad = config.imu.mount_pitch_rad = config.imu.mount_yaw_rad = 0.0;
  config.imu.lever_arm_x_m = 0.3;
  const double radius = 8.0;
  const double speed = 3.0;
  const SimulatedDrive sim = Simulate(config, DonutsRoute(4, radius, speed));
  const double g = config.imu.gravity_mps2;
  std::size_t steady = 0;
  std::size_t transient = 0;
  for (std::size_t k = 0; k < sim.truth.samples.size(); ++k) {
    const TruthSample& s = sim.truth.samples[k];
    const Eigen::Vector3d& f = sim.drive.imu.samples[k].accel_mps2;
    const double omega = s.omega_radps.z();
    // x_obs = Xdd - omega^2 x_c, y_obs = omega Xd + omega_dot x_c (Yd = 0).
    const double x_c = 0.3;
    EXPECT_NEAR(f.x(), s.forward_accel_mps2 - omega * omega * x_c, 1e-9);
    EXPECT_NEAR(f.y(), omega * s.speed_mps + s.omega_dot_radps2.z() * x_c, 1e-9);
    EXPECT_NEAR(f.z(), g, 1e-9);
    if (std::abs(s.speed_mps - speed) < 1e-9 && omega > 0.1 &&
        std::abs(s.omega_dot_radps2.z()) < 1e-12) {
      // Steady circling: omega = v / R, x_obs = -(v/R)^2 x_c, y_obs = v^2 / R.
      ++steady;
      EXPECT_NEAR(omega, speed / radius, 1e-9);
      EXPECT_NEAR(f.x(), -(speed / radius) * (speed / radius) * x_c, 1e-9);
      EXPECT_NEAR(f.y(), speed * speed / radius, 1e-9);
    } else if (std::abs(s.omega_dot_radps2.z()) > 1e-3) {
      ++transient;
    }
  }
  EXPECT_GT(steady, 1000u);
  EXPECT_GT(transient, 10u);
}

TEST(SimulatorPhysics, CalibratedIdealMagnetometerHasConstantMagnitude) {
  // GIVEN hard and soft iron and a hilly, banked drive, no noise.
  SimulationConfig config = testing::IdealConfig();
  config.motion.road_pitch_amplitude_rad = 3.0 * kDegToRad;
  config.motion.road_bank_amplitude_rad = 2.0 * kDegToRad;
  config.duration_s = 300.0;
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  const Eigen::Matrix3d inverse = sim.truth.constants.soft_iron.inverse();
  double raw_min = 1.0, raw_max = 0.0, min = 1.0, max = 0.0;
  for (const ImuSample& s : sim.drive.imu.samples) {
    const double raw = s.mag_tesla.norm();
    const double calibrated =
        (inverse * (s.mag_tesla - sim.truth.constants.hard_iron_tesla)).norm();
    raw_min = std::min(raw_min, raw);
    raw_max = std::max(raw_max, raw);
    min = std::min(min, calibrated);
    max = std::max(max, calibrated);
  }
  // THEN the raw magnitude varies by micro-tesla, the calibrated one not at all.
  EXPECT_GT(raw_max - raw_min, 5e-6);
  EXPECT_NEAR(min, config.mag.field_tesla, 1e-15);
  EXPECT_NEAR(max, config.mag.field_tesla, 1e-15);
}

TEST(SimulatorPhysics, MagnetometerYawOfALevelCarIsTheTruthPlusDeclination) {
  SimulationConfig config = testing::IdealConfig();
  config.imu.mount_roll_rad = config.imu.mount_pitch_rad = config.imu.mount_yaw_rad = 0.0;
  config.mag.hard_iron_tesla.setZero();
  config.mag.soft_iron.setIdentity();
  config.duration_s = 120.0;
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  for (std::size_t k = 0; k < sim.truth.samples.size(); k += 97) {
    const Eigen::Vector3d& m = sim.drive.imu.samples[k].mag_tesla;
    // MagneticYawEnu gives the ENU yaw with magnetic north taken as north: yaw + declination.
    const double yaw_from_mag = MagneticYawEnu(m.x(), m.y()) - config.mag.declination_rad;
    EXPECT_NEAR(WrapAngle(yaw_from_mag - sim.truth.samples[k].yaw_enu_rad), 0.0, 1e-9) << k;
  }
}

TEST(SimulatorPhysics, SpeedStaysWithinTheLimits) {
  SimulationConfig config = testing::IdealConfig();
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  bool reversed = false;
  for (const TruthSample& s : sim.truth.samples) {
    EXPECT_LE(s.speed_mps, 12.0 + 1e-9);
    EXPECT_GE(s.speed_mps, -config.motion.max_reverse_speed_mps - 1e-9);
    EXPECT_LE(s.forward_accel_mps2, config.motion.max_accel_mps2 + 1e-6);
    EXPECT_GE(s.forward_accel_mps2, -config.motion.max_brake_mps2 - 1e-6);
    EXPECT_LT(std::abs(s.omega_radps.z() * s.speed_mps),
              1.01 * config.motion.max_lateral_accel_mps2);
    reversed = reversed || s.speed_mps < -0.5;
  }
  EXPECT_TRUE(reversed);
  EXPECT_EQ(sim.truth.samples.front().speed_mps, 0.0);
  EXPECT_EQ(sim.truth.samples.back().speed_mps, 0.0);
}

TEST(SimulatorPhysics, IdealGpsReportsTheLaggedTruth) {
  SimulationConfig config = testing::IdealConfig();
  config.gps.latency_s = 0.2;
  config.gps.dropout_probability = 0.0;
  const SimulatedDrive sim = Simulate(config, testing::MixedRoute());
  ASSERT_EQ(sim.drive.gps.size(), sim.truth.gps.size());
  ASSERT_GT(sim.drive.gps.size(), 100u);
  const TimeNs t0 = sim.drive.imu.samples.front().time_ns;
  for (std::size_t k = 0; k < sim.truth.gps.size(); ++k) {
    EXPECT_EQ(sim.truth.gps[k].error_enu_m.norm(), 0.0);
    // The stamp is 0.4 s + k s; the truth behind it is the trajectory at stamp - 0.2 s, which for
    // an IMU rate of 40 Hz is an IMU sample time.
    const TimeNs lagged = sim.drive.gps.fixes[k].time_ns - SecondsToNanos(0.2);
    const std::size_t index = static_cast<std::size_t>((lagged - t0) / SecondsToNanos(0.025));
    ASSERT_LT(index, sim.truth.samples.size());
    EXPECT_LT((sim.truth.samples[index].position_enu_m - sim.truth.gps[k].true_enu_m).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace nav::sim
