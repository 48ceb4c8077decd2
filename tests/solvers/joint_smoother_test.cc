// Joint planar smoother: its functors against hand values and numeric derivatives, and a
// simulated city drive with all GPS, with a 60 s outage and without GPS.
#include "nav/solvers/joint_smoother.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/mag_calibration.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(JointSmootherFactors, MatchHandValuesAndNumericJacobians) {
  // Heading 90 deg (north) at both ends, speeds 9 and 11 over 0.5 s: 5 m north.
  double p0[2] = {1.0, 2.0}, p1[2] = {1.1, 7.0}, yaw0 = M_PI / 2, yaw1 = M_PI / 2;
  double v0 = 9.0, v1 = 11.0, r[2];
  PlanarMotionResidual{0.5, 0.1}(p0, p1, &yaw0, &yaw1, &v0, &v1, r);
  EXPECT_NEAR(r[0], 1.0, 1e-9);  // 0.1 m east / 0.1
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  // Across +-pi the midpoint heading is pi (west), not 0.
  double west0 = M_PI - 0.1, west1 = -M_PI + 0.1, q1[2] = {1.0 - 5.0, 2.0};
  PlanarMotionResidual{0.5, 0.1}(p0, q1, &west0, &west1, &v0, &v1, r);
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  GpsPositionResidual{0.25, Eigen::Vector2d(1.0, 3.0), 2.0}(p0, p1, r);
  EXPECT_NEAR(r[0], (0.75 * 1.0 + 0.25 * 1.1 - 1.0) / 2.0, 1e-12);
  EXPECT_NEAR(r[1], (0.75 * 2.0 + 0.25 * 7.0 - 3.0) / 2.0, 1e-12);
  double offset = 0.2, yaw = 3.1, level[2] = {0.0, 0.0}, gain = 2.0;
  MagHeadingResidualTilted{-3.0, 0.05}(&yaw, &offset, level, level, &gain,
                                       r);  // wrap(3.1 + 3.0 - 0.2) / 0.05
  EXPECT_NEAR(r[0], (5.9 - 2.0 * M_PI) / 0.05, 1e-9);
  // Heading east (psi_mag 0, alpha = 90 deg): a road pitch of 0.01 rad (case pitch 0.03, mounting
  // pitch 0.02) turns the reading by -k 0.01; roll does not matter heading east.
  double pitched[2] = {0.03, 0.03}, mounted[2] = {0.02, -0.01}, east = 0.0, none = 0.0;
  MagHeadingResidualTilted{0.0, 0.05}(&east, &none, pitched, mounted, &gain, r);
  EXPECT_NEAR(r[0], -(2.0 * 0.01) / 0.05, 1e-9);
  std::unique_ptr<ceres::CostFunction> motion(PlanarMotionResidual::Create(0.5, 0.1));
  testing::ExpectJacobiansMatchNumeric(*motion,
                                       {{1.0, 2.0}, {1.1, 7.0}, {3.0}, {-3.1}, {9.0}, {11.0}});
  std::unique_ptr<ceres::CostFunction> gps(
      GpsPositionResidual::Create(0.25, Eigen::Vector2d(1.0, 3.0), 2.0));
  testing::ExpectJacobiansMatchNumeric(*gps, {{1.0, 2.0}, {1.1, 7.0}});
  std::unique_ptr<ceres::CostFunction> mag(MagHeadingResidualTilted::Create(-3.0, 0.05));
  testing::ExpectJacobiansMatchNumeric(*mag, {{3.1}, {0.2}, {0.01, -0.02}, {-0.015, 0.005}, {2.2}});
}

TEST(JointSmootherFactors, AccelerometerTiltAndGpsDelayFunctors) {
  const double g = 9.8;
  // Forward: S_x = 1.2 m/s over T = 0.2 s, G = 0.1 rad, W2 = 0.06, pitch 0.02 rad, bias 0.05,
  // gyro bias 0.01, x_c 0.3, mu 0.02, v 10 -> 10.5.
  double v0 = 10.0, v1 = 10.5, ba = 0.05, bg = 0.01, tilt0[2] = {0.01, 0.0}, tilt1[2] = {0.03, 0.0};
  double geometry[3] = {0.3, 0.02, 0.04}, r[2];
  ForwardAccelResidual{1.2, 0.1, 0.06, 0.2, g, 0.1}(&v0, &v1, &ba, &bg, tilt0, tilt1, geometry, r);
  const double omega = 0.1 / 0.2 - 0.01;
  const double predicted =
      1.2 - 0.05 * 0.2 - g * 0.2 * std::sin(0.02) + 0.3 * 0.06 - 0.02 * omega * 10.25 * 0.2;
  EXPECT_NEAR(r[0], (0.5 - predicted) / 0.1, 1e-12);
  // Lateral: S_y = 1.1 m/s, dW = 0.05 rad/s, roll 0.005 rad (both keyframes).
  double roll0[2] = {0.0, 0.005}, roll1[2] = {0.0, 0.005};
  JointLateralAccelResidual{1.1, 0.1, 0.05, 0.2, g, 0.1}(&v0, &v1, &bg, roll0, roll1, geometry, r);
  const double lateral =
      omega * 10.25 * 0.2 + 0.3 * 0.05 + g * 0.2 * std::sin(0.005) - 0.02 * 0.5 + 0.04 * 0.2;
  EXPECT_NEAR(r[0], (1.1 - lateral) / 0.1, 1e-12);
  // Tilt: X_x = 0.002, X_y = -0.004 rad, G = 0.1 rad, biases (1e-3, 2e-3) rad/s, T = 0.2 s.
  double bias[2] = {1e-3, 2e-3}, a0[2] = {0.01, 0.02}, a1[2] = {0.016, 0.021};
  TiltProcessResidual{0.002, -0.004, 0.1, 0.2, 0.001}(a0, a1, bias, r);
  EXPECT_NEAR(r[0], (0.006 + (-0.004 - 2e-3 * 0.2) - 0.0205 * 0.1) / 0.001, 1e-9);
  EXPECT_NEAR(r[1], (0.001 - (0.002 - 1e-3 * 0.2) + 0.013 * 0.1) / 0.001, 1e-9);
  double mount[2] = {0.005, 0.01};
  RoadTiltResidual{0.1}(a0, mount, r);
  EXPECT_NEAR(r[0], 0.05, 1e-12);
  EXPECT_NEAR(r[1], 0.1, 1e-12);
  // GPS with a 0.1 s delay: 10 m east per 0.2 s interval, fix at w = 0.5 sees w - 0.5 (5 m).
  double p0[2] = {0.0, 0.0}, p1[2] = {10.0, 0.0}, delay = 0.1;
  GpsPositionDelayResidual{0.5, 0.2, Eigen::Vector2d(0.0, 1.0), 2.0}(p0, p1, &delay, r);
  EXPECT_NEAR(r[0], 0.0, 1e-12);
  EXPECT_NEAR(r[1], -0.5, 1e-12);

  std::unique_ptr<ceres::CostFunction> forward(
      ForwardAccelResidual::Create(1.2, 0.1, 0.06, 0.2, g, 0.1));
  testing::ExpectJacobiansMatchNumeric(
      *forward, {{10.0}, {10.5}, {0.05}, {0.01}, {0.01, 0.0}, {0.03, 0.01}, {0.3, 0.02, 0.04}});
  std::unique_ptr<ceres::CostFunction> side(
      JointLateralAccelResidual::Create(1.1, 0.1, 0.05, 0.2, g, 0.1));
  testing::ExpectJacobiansMatchNumeric(
      *side, {{10.0}, {10.5}, {0.01}, {0.01, 0.005}, {0.03, 0.004}, {0.3, 0.02, 0.04}});
  std::unique_ptr<ceres::CostFunction> tilt(
      TiltProcessResidual::Create(0.002, -0.004, 0.1, 0.2, 0.001));
  testing::ExpectJacobiansMatchNumeric(*tilt, {{0.01, 0.02}, {0.016, 0.021}, {1e-3, 2e-3}});
  std::unique_ptr<ceres::CostFunction> road(RoadTiltResidual::Create(0.1));
  testing::ExpectJacobiansMatchNumeric(*road, {{0.01, 0.02}, {0.005, 0.01}});
  std::unique_ptr<ceres::CostFunction> gps(
      GpsPositionDelayResidual::Create(0.5, 0.2, Eigen::Vector2d(0.0, 1.0), 2.0));
  testing::ExpectJacobiansMatchNumeric(*gps, {{0.0, 0.0}, {10.0, 0.0}, {0.1}});
}

struct SimCase {
  sim::SimulatedDrive drive;
  JointSmootherInput input;
  double t0_s = 0.0;
};

// A city drive (three laps with stops, turns, a roundabout and a U-turn) and the donuts
// calibration of the same car; stationary windows from the truth (an input of the smoother).
SimCase MakeCase(bool hilly = false) {
  sim::SimulationConfig config;
  if (hilly) {
    config.motion.road_pitch_amplitude_rad = 1.0 * kDeg;
    config.motion.road_bank_amplitude_rad = 0.5 * kDeg;
  }
  config.seed = 31;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  std::vector<Eigen::Vector2d> xy;
  for (const auto& s : donuts.drive.imu.samples) xy.push_back(s.mag_tesla.head<2>());
  const MagCalibrationOptions mag_options;
  const MagCalibration2d calibration = FitMagEllipse(xy, mag_options).calibration;
  config.seed = 32;
  const std::string route =
      "yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\nstraight 300\nstop 10\n"
      "turn right 20 90\nstraight 200\nroundabout 12 90\nstraight 300\nuturn left 10\n"
      "straight 400\nstop 5\nlaps 3\n";
  SimCase c{sim::Simulate(config, sim::ParseRouteText(route, "city", 13.0)), {}, 0.0};
  const auto& imu = c.drive.drive.imu.samples;
  c.t0_s = NanosToSeconds(imu.front().time_ns);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    c.input.time_s.push_back(NanosToSeconds(imu[k].time_ns) - c.t0_s);
    c.input.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    c.input.forward_accel_mps2.push_back(imu[k].accel_mps2.x());
    c.input.lateral_accel_mps2.push_back(imu[k].accel_mps2.y());
    c.input.gyro_x_radps.push_back(imu[k].gyro_radps.x());
    c.input.gyro_y_radps.push_back(imu[k].gyro_radps.y());
    c.input.mag_yaw_enu_rad.push_back(
        CalibratedYawEnu(calibration, Eigen::Vector2d(imu[k].mag_tesla.head<2>())));
    c.input.stationary.push_back(std::abs(c.drive.truth.samples[k].speed_mps) < 1e-3);
  }
  const auto& constants = c.drive.truth.constants;
  const LocalEnu enu(constants.origin_latitude_deg, constants.origin_longitude_deg,
                     constants.origin_altitude_m);
  for (const auto& fix : c.drive.drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    c.input.gps.push_back({NanosToSeconds(fix.time_ns) - c.t0_s, p.head<2>(), fix.hdop});
  }
  return c;
}

JointSmootherOptions Options(const SimCase& c) {
  JointSmootherOptions options;
  options.heading_offset_initial_rad = -c.drive.truth.constants.declination_rad;
  options.gps_latency_s = 0.0;  // estimated
  options.gps_sigma_m = 2.0;
  return options;
}

struct Errors {
  double position_rmse_m = 0.0;
  double heading_rmse_deg = 0.0;
};
Errors Evaluate(const SimCase& c, const JointSmootherResult& result, double from_s = -1e9,
                double to_s = 1e9) {
  double sum_p = 0.0, sum_h = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < c.input.time_s.size(); ++k) {
    const double t = c.input.time_s[k];
    if (t < from_s || t > to_s) continue;
    const auto& truth = c.drive.truth.samples[k];
    sum_p += (result.PositionAt(t) - truth.position_enu_m.head<2>()).squaredNorm();
    const double e = WrapAngle(result.YawAt(t) - truth.yaw_enu_rad);
    sum_h += e * e;
    ++count;
  }
  return {std::sqrt(sum_p / count), std::sqrt(sum_h / count) / kDeg};
}

TEST(SmoothDrive, SimulatedCityDriveAllGpsOutageAndDeadReckoning) {
  const SimCase c = MakeCase();
  // GPS alone, against the truth at the fixes.
  double gps_sum = 0.0;
  for (const auto& g : c.drive.truth.gps) gps_sum += g.error_enu_m.head<2>().squaredNorm();
  const double gps_rmse = std::sqrt(gps_sum / c.drive.truth.gps.size());

  const JointSmootherOptions all = Options(c);
  const JointSmootherResult smoothed = SmoothDrive(c.input, all);
  const Errors e_all = Evaluate(c, smoothed);

  JointSmootherOptions outage = Options(c);
  outage.gps_mode = GpsMode::kOutages;
  outage.outages = {{200.0, 260.0}};
  const JointSmootherResult gap = SmoothDrive(c.input, outage);
  const Errors e_gap = Evaluate(c, gap, 200.0, 260.0);

  JointSmootherOptions none = Options(c);
  none.gps_mode = GpsMode::kNone;
  none.heading_offset_initial_rad = smoothed.heading_offset_rad;  // learned with GPS
  const JointSmootherResult reckoned = SmoothDrive(c.input, none);
  const Errors e_none = Evaluate(c, reckoned);

  std::cout << "[ metric ] joint smoother (" << c.input.time_s.back() << " s, "
            << smoothed.keyframe_time_s.size() << " keyframes, " << smoothed.gps_factors
            << " GPS): position RMSE " << e_all.position_rmse_m << " m (GPS " << gps_rmse
            << " m), heading RMSE " << e_all.heading_rmse_deg << " deg; 60 s outage: RMSE "
            << e_gap.position_rmse_m << " m inside the gap; no GPS: heading RMSE "
            << e_none.heading_rmse_deg << " deg; solve " << smoothed.summary.total_time_in_seconds
            << " s, " << smoothed.summary.iterations.size() << " iterations, linear solver "
            << smoothed.summary.linear_solver_time_in_seconds << " s, jacobians "
            << smoothed.summary.jacobian_evaluation_time_in_seconds << " s\n";
  EXPECT_LT(e_all.position_rmse_m, gps_rmse);
  EXPECT_LT(e_all.heading_rmse_deg, 0.5);
  EXPECT_LT(e_gap.position_rmse_m, 5.0);
  EXPECT_LT(gap.gps_factors, smoothed.gps_factors);
  EXPECT_EQ(reckoned.gps_factors, 0u);
  EXPECT_LT(e_none.heading_rmse_deg, 1.0);

  // Warm-started from the all-GPS solve, the outage solve reaches the same trajectory (within
  // the solver tolerance: a few centimetres) in fewer iterations; other keyframes are an error.
  const JointSmootherResult warm = SmoothDrive(c.input, outage, smoothed);
  double largest_m = 0.0;
  for (std::size_t i = 0; i < gap.keyframe_time_s.size(); ++i) {
    largest_m = std::max(largest_m, (warm.position_enu_m[i] - gap.position_enu_m[i]).norm());
  }
  EXPECT_LT(largest_m, 0.03);
  EXPECT_LT(warm.summary.iterations.size(), gap.summary.iterations.size());
  JointSmootherResult other = smoothed;
  other.keyframe_time_s.pop_back();
  EXPECT_THROW(SmoothDrive(c.input, outage, other), Error);
}

const JointGlobalEstimate& Global(const JointSmootherResult& result, const std::string& name) {
  for (const auto& g : result.globals) {
    if (g.name == name) return g;
  }
  throw Error("no global " + name);
}

// Largest standard deviation of a 2x2 position covariance [m].
double Sigma(const Eigen::Matrix2d& covariance) {
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance).eigenvalues()(1));
}

TEST(SmoothDrive, HillyDriveRecoversLeverArmTiltLatencyAndCovariances) {
  // GIVEN the city drive on a hilly, banked road (grade 2 x 1 deg, bank 2 x 0.5 deg)
  const SimCase c = MakeCase(true);
  const auto& k = c.drive.truth.constants;
  JointSmootherOptions options = Options(c);
  options.outages = {{300.0, 360.0}};
  options.gps_mode = GpsMode::kOutages;
  options.estimate_mag_tilt_gain = true;
  options.mag_tilt_gain_initial = 2.0;  // mid-latitude guess; the truth is tan(66 deg)
  // WHEN smoothing with a 60 s GPS outage
  const JointSmootherResult result = SmoothDrive(c.input, options);
  ASSERT_TRUE(result.covariance_message.empty()) << result.covariance_message;
  // THEN x_c is within 3 cm of the truth and its 95 % interval holds it
  const JointGlobalEstimate& x_c = Global(result, "lever_arm_x_c");
  std::cout << "[ metric ] hilly drive: x_c " << x_c.value << " m [" << x_c.ci95_low << ", "
            << x_c.ci95_high << "] (truth " << k.lever_arm_m.x() << "); GPS latency "
            << result.gps_latency_s << " s (truth " << k.gps_latency_s << "); mount pitch "
            << result.mount_pitch_rad / kDeg << " deg (truth " << k.mount_pitch_rad / kDeg
            << "); magnetic tilt gain " << result.mag_tilt_gain << "\n";
  EXPECT_NEAR(x_c.value, k.lever_arm_m.x(), 0.03);
  EXPECT_LE(x_c.ci95_low, k.lever_arm_m.x());
  EXPECT_GE(x_c.ci95_high, k.lever_arm_m.x());
  EXPECT_NEAR(result.gps_latency_s, k.gps_latency_s, 0.05);
  EXPECT_NEAR(result.mag_tilt_gain, std::tan(66.0 * kDeg), 0.2);
  // ... the case pitch follows the road grade (after removing the mean, which the forward
  // accelerometer bias shares) within 0.25 deg RMS
  double mean_error = 0.0, sum = 0.0;
  std::vector<double> errors;
  for (std::size_t i = 0; i < result.keyframe_time_s.size(); ++i) {
    const std::size_t sample = static_cast<std::size_t>(
        std::lower_bound(c.input.time_s.begin(), c.input.time_s.end(), result.keyframe_time_s[i]) -
        c.input.time_s.begin());
    errors.push_back(result.pitch_rad[i] - c.drive.truth.samples[sample].pitch_rad);
    mean_error += errors.back() / static_cast<double>(result.keyframe_time_s.size());
  }
  for (double e : errors) sum += (e - mean_error) * (e - mean_error);
  const double pitch_rms_deg = std::sqrt(sum / static_cast<double>(errors.size())) / kDeg;
  std::cout << "[ metric ] hilly drive: case pitch RMS error " << pitch_rms_deg
            << " deg after removing the mean " << mean_error / kDeg << " deg\n";
  EXPECT_LT(pitch_rms_deg, 0.25);
  // ... and the position covariances: below the GPS sigma with GPS, growing inside the outage
  ASSERT_FALSE(result.covariance_keyframes.empty());
  ASSERT_EQ(result.covariance_keyframes.size(), result.position_covariance_m2.size());
  std::vector<double> with_gps;
  double inside = 0.0;
  for (std::size_t j = 0; j < result.covariance_keyframes.size(); ++j) {
    const double t = result.keyframe_time_s[result.covariance_keyframes[j]];
    const double sigma = Sigma(result.position_covariance_m2[j]);
    EXPECT_GT(sigma, 0.0);
    if (t > 100.0 && t < 290.0) {
      EXPECT_LT(sigma, options.gps_sigma_m) << "at " << t << " s";
      with_gps.push_back(sigma);
    }
    if (std::abs(t - 330.0) < 3.0) inside = sigma;
  }
  ASSERT_FALSE(with_gps.empty());
  std::nth_element(with_gps.begin(), with_gps.begin() + with_gps.size() / 2, with_gps.end());
  const double median = with_gps[with_gps.size() / 2];
  std::cout << "[ metric ] position sigma: median " << median << " m with GPS, " << inside
            << " m in the middle of the outage\n";
  EXPECT_GT(inside, 1.5 * median);
}

TEST(SmoothDrive, PositionCovarianceBlocksAreCappedOnLongDrives) {
  // GIVEN the city drive and a cap of 6 position blocks, far fewer than one every 10 s
  const SimCase c = MakeCase();
  JointSmootherOptions options = Options(c);
  options.position_covariance_max_blocks = 6;
  // WHEN smoothed
  const JointSmootherResult result = SmoothDrive(c.input, options);
  // THEN at most 6 blocks, evenly strided from the first keyframe, each a valid covariance
  ASSERT_FALSE(result.covariance_keyframes.empty());
  EXPECT_LE(result.covariance_keyframes.size(), 6u);
  EXPECT_GE(result.covariance_keyframes.size(), 5u);
  EXPECT_EQ(result.covariance_keyframes.front(), 0u);
  for (const Eigen::Matrix2d& covariance : result.position_covariance_m2) {
    EXPECT_GT(Sigma(covariance), 0.0);
  }
  options.position_covariance_max_blocks = 0;
  EXPECT_THROW(SmoothDrive(c.input, options), Error);
}

TEST(SmoothDrive, RejectsBadInput) {
  JointSmootherInput input;
  input.time_s = {0.0, 0.1, 0.2};
  input.gyro_z_radps = {0, 0, 0};
  input.forward_accel_mps2 = {0, 0, 0};
  input.mag_yaw_enu_rad = {0, 0};
  JointSmootherOptions options;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  input.mag_yaw_enu_rad = {0, 0, 0};
  options.gps_sigma_m = 0.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  options = JointSmootherOptions();
  options.road_tilt_sigma_rad = -1.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  options = JointSmootherOptions();
  input.gyro_x_radps = {0.0};
  EXPECT_THROW(SmoothDrive(input, options), Error);
}

// A fix stamped t describes the car at t - latency: PositionReportedAt applies the estimated
// latency, PositionAt does not (metrics against GPS use the first, against truth the second).
TEST(JointSmootherResult, PositionReportedAtAppliesTheEstimatedGpsLatency) {
  JointSmootherResult result;
  result.keyframe_time_s = {0.0, 1.0, 2.0};
  result.position_enu_m = {{0.0, 0.0}, {10.0, 0.0}, {20.0, 5.0}};
  result.gps_latency_s = 0.25;
  EXPECT_DOUBLE_EQ(result.PositionAt(1.5).x(), 15.0);
  EXPECT_DOUBLE_EQ(result.PositionReportedAt(1.5).x(), 12.5);
  EXPECT_DOUBLE_EQ(result.PositionReportedAt(1.5).y(), 1.25);
}

// The joint smoother's states and globals from the simulator's truth, as a warm start that the
// solve keeps (no iterations): the factors evaluated at the truth. The heading offset is the
// solved one (the circles' calibration leaves its own offset, no truth of it).
JointSmootherResult TruthAsStart(const SimCase& c, const JointSmootherResult& solved) {
  const auto& k = c.drive.truth.constants;
  JointSmootherResult truth = solved;
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero(), gyro_bias = Eigen::Vector3d::Zero();
  for (const auto& s : c.drive.truth.samples) {
    accel_bias += s.accel_bias_mps2 / static_cast<double>(c.drive.truth.samples.size());
    gyro_bias += s.gyro_bias_radps / static_cast<double>(c.drive.truth.samples.size());
  }
  for (std::size_t i = 0; i < truth.keyframe_time_s.size(); ++i) {
    const auto sample = static_cast<std::size_t>(
        std::lower_bound(c.input.time_s.begin(), c.input.time_s.end(), truth.keyframe_time_s[i]) -
        c.input.time_s.begin());
    const auto& s = c.drive.truth.samples[sample];
    truth.position_enu_m[i] = s.position_enu_m.head<2>();
    truth.yaw_enu_rad[i] = s.yaw_enu_rad;
    truth.speed_mps[i] = s.speed_mps;
    truth.gyro_bias_radps[i] = s.gyro_bias_radps.z();
    truth.accel_bias_mps2[i] = s.accel_bias_mps2.x();
    truth.pitch_rad[i] = s.pitch_rad + k.mount_pitch_rad;
    truth.roll_rad[i] = s.roll_rad + k.mount_roll_rad;
  }
  truth.lever_arm_m = k.lever_arm_m.x();
  truth.mount_yaw_rad = k.mount_yaw_rad;
  truth.lateral_accel_bias_mps2 = accel_bias.y();
  truth.mount_pitch_rad = k.mount_pitch_rad;
  truth.mount_roll_rad = k.mount_roll_rad;
  truth.gyro_x_bias_radps = gyro_bias.x();
  truth.gyro_y_bias_radps = gyro_bias.y();
  truth.gps_latency_s = k.gps_latency_s;
  return truth;
}

double FamilyRms(const JointSmootherResult& result, const std::string& name) {
  for (const JointFactorFamily& f : result.factor_families) {
    if (f.name == name) return f.rms_whitened;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(SmoothDrive, AccelerometerDensitiesFromTheDataFitAtTheTruthAndTheSolution) {
  // GIVEN the hilly city drive, its accelerometer densities from the keyframe windows' scatter
  // (pipeline::WindowMeanDensity, as nav optimise sets them)
  const SimCase c = MakeCase(true);
  JointSmootherOptions options = Options(c);
  options.compute_covariance = false;
  const double dt = c.input.time_s[1] - c.input.time_s[0];
  options.accel_noise_density_mps2_per_sqrt_hz =
      pipeline::WindowMeanDensity(c.input.forward_accel_mps2, dt, options.keyframe_stride);
  options.lateral_accel_noise_density_mps2_per_sqrt_hz =
      pipeline::WindowMeanDensity(c.input.lateral_accel_mps2, dt, options.keyframe_stride);
  const JointSmootherResult solved = SmoothDrive(c.input, options);
  // WHEN the same factors are evaluated at the simulator's truth (no solve)
  JointSmootherOptions at_truth = options;
  at_truth.solve = false;
  const JointSmootherResult truth = SmoothDrive(c.input, at_truth, TruthAsStart(c, solved));
  for (const JointFactorFamily& f : solved.factor_families) {
    std::cout << "[ metric ] " << f.name << ": whitened RMS " << f.rms_whitened
              << " at the solution, " << FamilyRms(truth, f.name) << " at the truth (" << f.rows
              << " rows)\n";
    // THEN no family is over-weighted at the solution
    EXPECT_LT(f.rms_whitened, 2.0) << f.name;
  }
  std::cout << "[ metric ] accelerometer densities from the data: forward "
            << options.accel_noise_density_mps2_per_sqrt_hz << ", lateral "
            << options.lateral_accel_noise_density_mps2_per_sqrt_hz << " m/s^2/sqrt(Hz)\n";
  // ... both accelerometers' whitened RMS at the truth is within [0.5, 2] (the density is the
  // data's; at the fixed 0.02 / 0.03 it was 0.34 / 0.25), and the lateral one's at the solution
  // too (its rows have little leverage: the speed comes from the forward axis and GPS; the
  // forward rows' residuals are absorbed by the speed states, 0.05 at the solution)
  for (const char* name : {"forward_accel", "lateral_accel"}) {
    EXPECT_GT(FamilyRms(truth, name), 0.5) << name;
    EXPECT_LT(FamilyRms(truth, name), 2.0) << name;
  }
  EXPECT_GT(FamilyRms(solved, "lateral_accel"), 0.5);
  EXPECT_LT(FamilyRms(solved, "lateral_accel"), 2.0);
  // ... and the fixed densities leave both under-weighted at the truth (the test can fail)
  JointSmootherOptions fixed = at_truth;
  fixed.accel_noise_density_mps2_per_sqrt_hz =
      JointSmootherOptions().accel_noise_density_mps2_per_sqrt_hz;
  fixed.lateral_accel_noise_density_mps2_per_sqrt_hz =
      JointSmootherOptions().lateral_accel_noise_density_mps2_per_sqrt_hz;
  const JointSmootherResult fixed_truth = SmoothDrive(c.input, fixed, TruthAsStart(c, solved));
  EXPECT_LT(FamilyRms(fixed_truth, "lateral_accel"), 0.5);
}

TEST(WindowMeanDensity, IsTheWindowIntegralsWhiteNoiseDensity) {
  // GIVEN white noise of sigma 0.1 per sample at 40 Hz on a slow sinusoid (a driving signal)
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 0.1);
  std::vector<double> x;
  for (int k = 0; k < 40000; ++k) x.push_back(2.0 * std::sin(0.2 * k * 0.025) + normal(rng));
  // THEN the density is the noise's, sigma sqrt(dt) = 0.0158 (within 5 %), per sample and per
  // keyframe window
  for (int stride : {1, 8}) {
    EXPECT_NEAR(pipeline::WindowMeanDensity(x, 0.025, stride), 0.1 * std::sqrt(0.025), 0.0008)
        << stride;
  }
  // ... NaN samples skip their windows; too few windows: NaN
  x[100] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NEAR(pipeline::WindowMeanDensity(x, 0.025, 8), 0.1 * std::sqrt(0.025), 0.0008);
  EXPECT_TRUE(std::isnan(pipeline::WindowMeanDensity({1.0, 2.0, 3.0}, 0.025, 2)));
}

}  // namespace
}  // namespace nav::solvers
