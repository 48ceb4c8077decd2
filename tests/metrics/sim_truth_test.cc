// The simulator-truth quantities of nav/metrics/sim_truth.h: the accelerometer bias and gravity
// along the case x axis, the level-equivalent magnetometer reading with the true calibration's
// yaw, and the truth outside the magnetic disturbance bursts.
#include "nav/metrics/sim_truth.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "nav/core/frames.h"
#include "nav/sim/imu_model.h"
#include "nav/sim/route.h"

namespace nav::metrics {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(AccelBiasTruthTest, GravityAlongTheCaseXAxisIsGTimesSineOfTheCasePitch) {
  // GIVEN a vehicle pitched 2 deg nose up (rolled 3 deg) and a case mounted 1 deg nose down
  sim::Truth truth;
  truth.constants.gravity_mps2 = 9.8;
  truth.constants.mount = sim::MountRotation(0.0, -1.0 * kDeg, 0.0);
  sim::TruthSample s;
  s.time_ns = 3'000'000'000;
  s.yaw_enu_rad = 0.7;
  s.pitch_rad = 2.0 * kDeg;
  s.roll_rad = 3.0 * kDeg;
  s.accel_bias_mps2 = {0.03, -0.01, 0.02};
  truth.samples.push_back(s);
  // WHEN building the bias truth 1 s after the origin
  const AccelBiasTruth b = AccelBiasTruthSeries(truth, 2'000'000'000);
  // THEN the case x bias is kept and gravity is g times the elevation of the case x axis,
  // sin(p_v) cos(p_m) + cos(p_v) sin(p_m) cos(roll) (the yaw does not enter; about sin(2 - 1 deg))
  ASSERT_EQ(b.t_s.size(), 1u);
  EXPECT_DOUBLE_EQ(b.t_s[0], 1.0);
  EXPECT_DOUBLE_EQ(b.bias_x_mps2[0], 0.03);
  const double elevation = std::sin(2.0 * kDeg) * std::cos(-1.0 * kDeg) +
                           std::cos(2.0 * kDeg) * std::sin(-1.0 * kDeg) * std::cos(3.0 * kDeg);
  EXPECT_NEAR(b.gravity_x_mps2[0], 9.8 * elevation, 1e-12);
  EXPECT_NEAR(b.gravity_x_mps2[0], 9.8 * std::sin(1.0 * kDeg), 1e-3);
}

TEST(AccelBiasTruthTest, RmsErrorInterpolatesTheEstimateAndSkipsTimesOutsideIt) {
  // GIVEN an estimate rising linearly from 0 to 1 over [0, 1] s, truth 0.25 below it, and one
  // truth sample past its end
  const std::vector<double> estimate_t = {0.0, 1.0}, estimate = {0.0, 1.0};
  const std::vector<double> truth_t = {0.0, 0.5, 1.0, 2.0};
  const std::vector<double> truth = {-0.25, 0.25, 0.75, 0.0};
  // THEN the RMS error is 0.25 (the sample at 2 s left out)
  EXPECT_NEAR(RmsErrorAtTruthTimes(estimate_t, estimate, truth_t, truth), 0.25, 1e-12);
  EXPECT_TRUE(std::isnan(RmsErrorAtTruthTimes(estimate_t, estimate, {5.0}, {0.0})));
}

// A short hilly, banked drive; mag_noise = false: no magnetometer noise or disturbances.
sim::SimulatedDrive HillyDrive(bool mag_noise) {
  sim::SimulationConfig config;
  config.seed = 7;
  config.mag_noise = mag_noise;
  config.mag.disturbance_rate_per_min = 6.0;  // several bursts in this short drive
  config.motion.road_pitch_amplitude_rad = 2.0 * kDeg;
  config.motion.road_bank_amplitude_rad = 1.5 * kDeg;
  const std::string route =
      "yaw_deg 30\nspeed 12\nstraight 300\nturn left 20 90\nstraight 200\nroundabout 15 270\n"
      "straight 300\n";
  return sim::Simulate(config, sim::ParseRouteText(route, "hills", 12));
}

struct DriveSeries {
  std::vector<double> t_s;
  std::vector<Eigen::Vector2d> mag_xy_tesla;
};
DriveSeries Series(const sim::SimulatedDrive& sim) {
  DriveSeries out;
  const TimeNs t0 = sim.drive.imu.samples.front().time_ns;
  for (const auto& s : sim.drive.imu.samples) {
    out.t_s.push_back(NanosToSeconds(s.time_ns - t0));
    out.mag_xy_tesla.push_back(s.mag_tesla.head<2>());
  }
  return out;
}

TEST(LevelMagnetometerTest, TrueCalibrationOnLevelEquivalentReadingsGivesTheTrueYaw) {
  // GIVEN a noise-free drive on a hilly, banked road (2 deg grades, 1.5 deg bank) with the
  // simulator's soft/hard iron and mounting angles
  const sim::SimulatedDrive sim = HillyDrive(false);
  const DriveSeries series = Series(sim);
  const TimeNs t0 = sim.drive.imu.samples.front().time_ns;
  // WHEN making every reading level with the true tilt and applying the true calibration
  const LevelMagSamples level =
      LevelMagnetometerSamples(sim.truth, t0, series.t_s, series.mag_xy_tesla);
  // THEN the yaw equals the true yaw up to one constant (the declination) to 1e-6 deg, while the
  // raw tilted readings with the same calibration are off by tenths of a degree
  ASSERT_EQ(level.t_s.size(), sim.truth.samples.size());
  const HorizontalMagTruth cal = TrueHorizontalCalibration(sim.truth.constants);
  const double offset =
      WrapAngle(level.true_calibration_yaw_enu_rad[0] - sim.truth.samples[0].yaw_enu_rad);
  double worst = 0.0, worst_tilted = 0.0;
  for (std::size_t k = 0; k < level.t_s.size(); ++k) {
    const double yaw = sim.truth.samples[k].yaw_enu_rad;
    worst =
        std::max(worst, std::abs(WrapAngle(level.true_calibration_yaw_enu_rad[k] - yaw - offset)));
    const Eigen::Vector2d u = cal.map.inverse() * (series.mag_xy_tesla[k] - cal.center_tesla);
    worst_tilted =
        std::max(worst_tilted, std::abs(WrapAngle(MagneticYawEnu(u.x(), u.y()) - yaw - offset)));
  }
  EXPECT_LT(worst / kDeg, 1e-6);
  EXPECT_GT(worst_tilted / kDeg, 0.5);
  // AND that constant is the declination (the field's angle east of north)
  EXPECT_NEAR(offset, sim.truth.constants.declination_rad, 1e-9);
}

TEST(LevelMagnetometerTest, SamplesWithoutAMatchingImuTimeOrReadingAreLeftOut) {
  // GIVEN a truth of 3 samples, IMU series with the middle time missing and the last reading NaN
  const sim::SimulatedDrive sim = HillyDrive(false);
  sim::Truth truth = sim.truth;
  truth.samples.resize(3);
  const DriveSeries all = Series(sim);
  const std::vector<double> t_s = {all.t_s[0], all.t_s[2]};
  const std::vector<Eigen::Vector2d> mag = {all.mag_xy_tesla[0], Eigen::Vector2d::Constant(kNaN)};
  // WHEN building the level samples
  const LevelMagSamples level =
      LevelMagnetometerSamples(truth, sim.drive.imu.samples.front().time_ns, t_s, mag);
  // THEN only the first sample is kept
  ASSERT_EQ(level.t_s.size(), 1u);
  EXPECT_DOUBLE_EQ(level.t_s[0], 0.0);
}

TEST(OutsideMagDisturbancesTest, KeepsExactlyTheUndisturbedSamples) {
  // GIVEN a drive with the simulator's disturbance bursts
  const sim::SimulatedDrive sim = HillyDrive(true);
  const Truth truth = TruthFromSimulation(sim.truth, sim.drive.imu.samples.front().time_ns,
                                          Eigen::Vector2d::Zero());
  std::size_t disturbed = 0;
  for (const auto& s : sim.truth.samples) disturbed += s.mag_disturbance_tesla.norm() > 0.0;
  ASSERT_GT(disturbed, 0u);
  // WHEN restricting the truth
  const Truth outside = OutsideMagDisturbances(truth, sim.truth);
  // THEN the disturbed samples are gone and the rest kept in order with all their fields
  ASSERT_EQ(outside.t_s.size(), truth.t_s.size() - disturbed);
  EXPECT_EQ(outside.yaw_enu_rad.size(), outside.t_s.size());
  EXPECT_EQ(outside.east_m.size(), outside.t_s.size());
  for (std::size_t i = 1; i < outside.t_s.size(); ++i)
    EXPECT_LT(outside.t_s[i - 1], outside.t_s[i]);
}

}  // namespace
}  // namespace nav::metrics
