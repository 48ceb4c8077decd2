// The simulator's drive-time realism (WithDriveRealism): local magnetic anomalies turn the
// magnetic heading by the truth's mag_anomaly_rad, an extra hard iron shifts every reading, and a
// gyro z scale-factor error is in the gyro and the truth; the realistic MEMS gyro's bias
// instability is Gauss-Markov with its sigma and time, its scale asymmetry and g-sensitivity follow
// the turns; off by default, and switching it on leaves every other random stream as it was.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "nav/core/units.h"
#include "nav/sim/imu_model.h"
#include "nav/sim/simulator.h"
#include "sim_test_support.h"

namespace nav::sim {
namespace {

// The mixed route with the realism's anomalies only (no bursts, no magnetometer noise), so that
// two runs differ by the anomaly alone.
SimulationConfig AnomaliesOnly(double rate_per_min) {
  SimulationConfig config;
  config.mag.disturbance_rate_per_min = 0.0;
  config.mag.noise_density_tesla = 0.0;
  config.mag.anomaly_rate_per_min = rate_per_min;
  return config;
}

// Heading of the calibrated horizontal field W^-1 (m - h) in the case's x/y axes [rad].
double CalibratedHeading(const TruthConstants& k, const Eigen::Vector3d& m) {
  const Eigen::Vector3d u = k.soft_iron.inverse() * (m - k.hard_iron_tesla);
  return std::atan2(u.x(), u.y());
}

TEST(DriveRealism, OffByDefault) {
  const SimulatedDrive sim = Simulate(SimulationConfig(), testing::MixedRoute());
  for (const TruthSample& s : sim.truth.samples) ASSERT_EQ(s.mag_anomaly_rad, 0.0);
  const SimulationConfig d;
  EXPECT_EQ(d.mag.extra_hard_iron_tesla.norm(), 0.0);
  EXPECT_EQ(d.imu.gyro_z_scale_offset, 0.0);
}

TEST(DriveRealism, AnomaliesAreInTheTruthAndTurnTheMagneticHeading) {
  // GIVEN the mixed route with anomalies (6 a minute) and the same without
  const SimulatedDrive with = Simulate(AnomaliesOnly(6.0), testing::MixedRoute());
  const SimulatedDrive without = Simulate(AnomaliesOnly(0.0), testing::MixedRoute());
  ASSERT_EQ(with.truth.samples.size(), without.truth.samples.size());
  const TruthConstants& k = with.truth.constants;
  const double dt = 1.0 / k.imu_rate_hz;
  std::vector<double> peaks, lengths;
  double peak = 0.0, length = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < with.truth.samples.size(); ++i) {
    const double e = with.truth.samples[i].mag_anomaly_rad;
    // THEN the calibrated heading moved by e: a magnetic heading reads yaw + e (the case's
    // x/y plane is tilted 1 deg, so the vertical field leaks into it: 5 % of e and 0.1 deg)
    const double moved = WrapAngle(CalibratedHeading(k, with.drive.imu.samples[i].mag_tesla) -
                                   CalibratedHeading(k, without.drive.imu.samples[i].mag_tesla));
    worst = std::max(worst, std::abs(moved - e) - 0.05 * std::abs(e));
    // AND its field change is in the truth's disturbance
    const Eigen::Vector3d change =
        with.drive.imu.samples[i].mag_tesla - without.drive.imu.samples[i].mag_tesla;
    ASSERT_NEAR((change - with.truth.samples[i].mag_disturbance_tesla).norm(), 0.0, 1e-15);
    if (e != 0.0) {
      peak = std::max(peak, std::abs(e));
      length += dt;
    } else if (length > 0.0) {
      peaks.push_back(peak);
      lengths.push_back(length);
      peak = length = 0.0;
    }
  }
  EXPECT_LT(worst, 0.1 * kDegToRad) << "rad";
  // AND the anomalies are several, their isolated peaks within 5-15 deg and lengths 2-20 s
  // (overlapping ones add: a run may be longer and larger)
  ASSERT_GE(peaks.size(), 3u);
  for (std::size_t j = 0; j < peaks.size(); ++j) {
    EXPECT_GT(peaks[j], 4.9 * kDegToRad) << j;
    EXPECT_GT(lengths[j], 2.0 - 2.0 * dt) << j;
    if (lengths[j] < 20.0) {
      EXPECT_LT(peaks[j], 15.0 * kDegToRad + 1e-9) << j;
    }
  }
}

TEST(DriveRealism, ExtraHardIronAndGyroScaleAreInTheReadingsAndTheTruth) {
  const SimulationConfig plain;
  const SimulationConfig real = WithDriveRealism(plain);
  // Without the anomalies and the gyro's in-run errors (tested below): the scale offset and
  // the extra hard iron alone.
  SimulationConfig no_anomalies = real;
  no_anomalies.mag.anomaly_rate_per_min = 0.0;
  no_anomalies.imu.gyro_bias_instability_radps = 0.0;
  no_anomalies.imu.gyro_z_scale_asymmetry = 0.0;
  no_anomalies.imu.gyro_z_g_sensitivity.setZero();
  const SimulatedDrive a = Simulate(plain, testing::MixedRoute());
  const SimulatedDrive b = Simulate(no_anomalies, testing::MixedRoute());
  const Eigen::Vector3d extra = real.mag.extra_hard_iron_tesla;
  EXPECT_NEAR(extra.norm(), 0.02 * plain.mag.field_tesla, 1e-12);
  EXPECT_NEAR(
      (b.truth.constants.hard_iron_tesla - a.truth.constants.hard_iron_tesla - extra).norm(), 0.0,
      1e-18);
  EXPECT_NEAR(b.truth.constants.gyro_scale.z() - a.truth.constants.gyro_scale.z(), 0.015, 1e-15);
  EXPECT_EQ(b.truth.constants.gyro_scale.x(), a.truth.constants.gyro_scale.x());
  ASSERT_EQ(a.drive.imu.samples.size(), b.drive.imu.samples.size());
  double turned = 0.0;
  for (std::size_t i = 0; i < a.drive.imu.samples.size(); ++i) {
    const ImuSample& x = a.drive.imu.samples[i];
    const ImuSample& y = b.drive.imu.samples[i];
    // Every reading moved by the extra hard iron exactly; the same noise draws.
    ASSERT_NEAR((y.mag_tesla - x.mag_tesla - extra).norm(), 0.0, 1e-15) << i;
    ASSERT_EQ(y.accel_mps2, x.accel_mps2) << i;
    ASSERT_EQ(y.gyro_radps.x(), x.gyro_radps.x()) << i;
    // The gyro z reading grew by 1.5 % of the case's true rate.
    const double rate = a.truth.samples[i].omega_radps.z();
    ASSERT_NEAR(y.gyro_radps.z() - x.gyro_radps.z(), 0.015 * rate, 1e-4 * std::abs(rate) + 1e-12)
        << i;
    turned = std::max(turned, std::abs(rate));
  }
  EXPECT_GT(turned, 0.3);  // the route turns
  // The anomalies draw from their own stream: the realism's drive keeps the GPS of the plain one.
  const SimulatedDrive c = Simulate(real, testing::MixedRoute());
  ASSERT_EQ(c.drive.gps.fixes.size(), a.drive.gps.fixes.size());
  for (std::size_t j = 0; j < a.drive.gps.fixes.size(); ++j) {
    ASSERT_EQ(c.drive.gps.fixes[j].latitude_deg, a.drive.gps.fixes[j].latitude_deg);
  }
}

// A parked hour with the gyro's bias instability as its only varying bias.
SimulationConfig ParkedWithInstability(double sigma_radps, double tau_s) {
  SimulationConfig config;
  config.duration_s = 3600.0;
  config.lead_in_s = 3610.0;
  config.imu.gyro_bias_walk = 0.0;
  config.imu.bias_step_rate_per_hour = 0.0;
  config.imu.gyro_bias_instability_radps = sigma_radps;
  config.imu.gyro_bias_instability_time_s = tau_s;
  return config;
}

TEST(GyroRealism, OffByDefaultAndOnInTheDriveRealism) {
  EXPECT_FALSE(RealisticGyro(ImuConfig()));
  const ImuConfig real = WithDriveRealism(SimulationConfig()).imu;
  EXPECT_TRUE(RealisticGyro(real));
  EXPECT_NEAR(real.gyro_bias_instability_radps * kRadToDeg * 3600.0, 10.0, 1e-12);  // deg/h
  EXPECT_EQ(real.gyro_z_scale_asymmetry, 0.005);
}

TEST(GyroRealism, BiasInstabilityIsGaussMarkovWithTheConfiguredSigmaAndTime) {
  // GIVEN a parked hour, instability 20 deg/h with tau 20 s (180 correlation times), no walk
  const double sigma = 20.0 * kDegToRad / 3600.0;
  const double tau = 20.0;
  const SimulatedDrive sim = Simulate(ParkedWithInstability(sigma, tau), testing::MixedRoute());
  const double rate = sim.truth.constants.imu_rate_hz;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> c;
    for (const TruthSample& t : sim.truth.samples) c.push_back(t.gyro_bias_radps[axis]);
    double mean = 0.0;
    for (double v : c) mean += v / c.size();
    const auto lag = static_cast<std::size_t>(std::lround(tau * rate));
    double var = 0.0, cov = 0.0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      var += (c[i] - mean) * (c[i] - mean);
      if (i + lag < c.size()) cov += (c[i] - mean) * (c[i + lag] - mean);
    }
    // THEN the truth's bias (turn-on + instability) varies with the configured sigma (within
    // 20 %: the estimate's own spread is about 8 %) and is correlated e^-1 at one tau
    EXPECT_NEAR(std::sqrt(var / c.size()) / sigma, 1.0, 0.2) << axis;
    EXPECT_NEAR(cov / var, std::exp(-1.0), 0.12) << axis;
  }
  // AND the reading carries it: parked, the gyro's mean over the hour minus the truth's mean bias
  // is the noise's alone (the true rate is zero)
  double reading = 0.0, bias = 0.0;
  for (std::size_t i = 0; i < sim.truth.samples.size(); ++i) {
    reading += sim.drive.imu.samples[i].gyro_radps.z();
    bias += sim.truth.samples[i].gyro_bias_radps.z();
  }
  const double n = static_cast<double>(sim.truth.samples.size());
  EXPECT_NEAR((reading - bias) / n, 0.0, 1e-5);  // noise + vibration mean, far below 20 deg/h
}

// The mixed route with the accelerometer exact but for its mounting (no noise, bias, scale or
// vibration), so that its reading is the case's specific force.
SimulationConfig ExactAccel() {
  SimulationConfig config;
  config.imu.accel_noise_density = 0.0;
  config.imu.accel_bias_sigma_mps2 = 0.0;
  config.imu.accel_bias_walk = 0.0;
  config.imu.accel_bias_step_sigma_mps2 = 0.0;
  config.imu.accel_scale_sigma = 0.0;
  config.imu.vibration_accel_amplitude_mps2 = 0.0;
  config.imu.vibration_accel_noise_mps2 = 0.0;
  return config;
}

TEST(GyroRealism, AsymmetryAndGSensitivityFollowTheTurns) {
  // GIVEN the mixed route plain and with a 0.5 % z scale asymmetry and a g-sensitivity of
  // (0.02, 0.05) deg/s/g
  const SimulationConfig plain = ExactAccel();
  SimulationConfig real = plain;
  real.imu.gyro_z_scale_asymmetry = 0.005;
  const Eigen::Vector2d k = Eigen::Vector2d(0.02, 0.05) * kDegToRad / kStandardGravityMps2;
  real.imu.gyro_z_g_sensitivity = k;
  const SimulatedDrive a = Simulate(plain, testing::MixedRoute());
  const SimulatedDrive b = Simulate(real, testing::MixedRoute());
  ASSERT_EQ(a.drive.imu.samples.size(), b.drive.imu.samples.size());
  const Eigen::Matrix3d mount_t = a.truth.constants.mount.transpose();
  double left = 0.0, right = 0.0;
  for (std::size_t i = 0; i < a.drive.imu.samples.size(); ++i) {
    const ImuSample& x = a.drive.imu.samples[i];
    const ImuSample& y = b.drive.imu.samples[i];
    // THEN only the z gyro changed, by a |w_z| + k . f (case axes), the same noise draws
    ASSERT_EQ(y.accel_mps2, x.accel_mps2) << i;
    ASSERT_EQ(y.gyro_radps.head<2>(), x.gyro_radps.head<2>()) << i;
    ASSERT_EQ(y.mag_tesla, x.mag_tesla) << i;
    const double w_z = (mount_t * a.truth.samples[i].omega_radps).z();
    const double expected = 0.005 * std::abs(w_z) + k.dot(x.accel_mps2.head<2>());
    ASSERT_NEAR(y.gyro_radps.z() - x.gyro_radps.z(), expected, 1e-12) << i;
    // AND the asymmetry is a scale error of +0.5 % turning left and -0.5 % turning right
    if (w_z > 0.2)
      left = (y.gyro_radps.z() - x.gyro_radps.z() - k.dot(x.accel_mps2.head<2>())) / w_z;
    if (w_z < -0.2)
      right = (y.gyro_radps.z() - x.gyro_radps.z() - k.dot(x.accel_mps2.head<2>())) / w_z;
  }
  EXPECT_NEAR(left, 0.005, 1e-9);
  EXPECT_NEAR(right, -0.005, 1e-9);
}

TEST(GyroRealism, InstabilityDrawsFromItsOwnStream) {
  // GIVEN the mixed route plain and with the instability
  const SimulationConfig plain;
  SimulationConfig real = plain;
  real.imu.gyro_bias_instability_radps = 10.0 * kDegToRad / 3600.0;
  const SimulatedDrive a = Simulate(plain, testing::MixedRoute());
  const SimulatedDrive b = Simulate(real, testing::MixedRoute());
  // THEN every other sensor keeps its bits and the gyro differs by the truth's bias change
  double largest = 0.0;
  for (std::size_t i = 0; i < a.drive.imu.samples.size(); ++i) {
    const ImuSample& x = a.drive.imu.samples[i];
    const ImuSample& y = b.drive.imu.samples[i];
    ASSERT_EQ(y.accel_mps2, x.accel_mps2) << i;
    ASSERT_EQ(y.mag_tesla, x.mag_tesla) << i;
    const Eigen::Vector3d change =
        b.truth.samples[i].gyro_bias_radps - a.truth.samples[i].gyro_bias_radps;
    ASSERT_NEAR((y.gyro_radps - x.gyro_radps - change).norm(), 0.0, 1e-15) << i;
    largest = std::max(largest, change.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 1e-5);  // it is there: several deg/h
  ASSERT_EQ(a.drive.gps.fixes.size(), b.drive.gps.fixes.size());
  for (std::size_t j = 0; j < a.drive.gps.fixes.size(); ++j) {
    ASSERT_EQ(a.drive.gps.fixes[j].latitude_deg, b.drive.gps.fixes[j].latitude_deg);
  }
}

}  // namespace
}  // namespace nav::sim
