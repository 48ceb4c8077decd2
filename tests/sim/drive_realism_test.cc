// The simulator's drive-time realism (WithDriveRealism): local magnetic anomalies turn the
// magnetic heading by the truth's mag_anomaly_rad, an extra hard iron shifts every reading, and a
// gyro z scale-factor error is in the gyro and the truth; off by default, and switching it on
// leaves every other random stream as it was.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "nav/core/units.h"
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
  SimulationConfig no_anomalies = real;
  no_anomalies.mag.anomaly_rate_per_min = 0.0;
  const SimulatedDrive a = Simulate(plain, testing::MixedRoute());
  const SimulatedDrive b = Simulate(no_anomalies, testing::MixedRoute());
  const Eigen::Vector3d extra = real.mag.extra_hard_iron_tesla;
  EXPECT_NEAR(extra.norm(), 0.02 * plain.mag.field_tesla, 1e-12);
  EXPECT_NEAR(
      (b.truth.constants.hard_iron_tesla - a.truth.constants.hard_iron_tesla - extra).norm(), 0.0,
      1e-18);
  EXPECT_NEAR(b.truth.constants.gyro_scale.z() - a.truth.constants.gyro_scale.z(), 0.01, 1e-15);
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
    // The gyro z reading grew by 1 % of the case's true rate.
    const double rate = a.truth.samples[i].omega_radps.z();
    ASSERT_NEAR(y.gyro_radps.z() - x.gyro_radps.z(), 0.01 * rate, 1e-4 * std::abs(rate) + 1e-12)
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

}  // namespace
}  // namespace nav::sim
