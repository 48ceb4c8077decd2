// Forward speed and accelerometer bias: functors against hand values and numeric derivatives,
// and recovery of a known piecewise-constant bias on a synthetic stop-and-go drive.
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/priors.h"

#include <cmath>
#include <iostream>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/solvers/accel_bias_factors.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

struct Drive {
  AccelBiasInput input;
  std::vector<double> true_speed_mps;
  std::vector<double> true_bias_mps2;
};

// Ten minutes at 40 Hz of 75 s cycles: 15 s stopped, 8 s at +1.5 m/s^2, 40 s cruising with a
// gentle +-0.3 m/s^2 swell, 6 s at -2 m/s^2, 6 s stopped. The bias changes each time the car
// leaves a stop (uniform in +-0.2 m/s^2); accelerometer noise 0.05 m/s^2 per sample; GPS speed
// at 1 Hz with 0.1 m/s noise and a 3 m/s spike every 100 s.
Drive MakeDrive(unsigned seed, bool with_gps) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> accel_noise(0.0, 0.05), gps_noise(0.0, 0.1);
  std::uniform_real_distribution<double> bias_draw(-0.2, 0.2);
  Drive drive;
  double v = 0.0, bias = bias_draw(rng);
  bool was_stopped = true;
  for (int k = 0; k < 24000; ++k) {
    const double t = 0.025 * k;
    const double phase = std::fmod(t, 75.0);
    double a = 0.0;
    const bool stopped = phase < 15.0 || phase >= 69.0;
    if (phase >= 15.0 && phase < 23.0) a = 1.5;
    if (phase >= 23.0 && phase < 63.0) a = 0.3 * std::sin(2.0 * M_PI * (phase - 23.0) / 20.0);
    if (phase >= 63.0 && phase < 69.0) a = -2.0;
    if (was_stopped && !stopped) bias = bias_draw(rng);
    was_stopped = stopped;
    drive.input.time_s.push_back(t);
    drive.input.forward_accel_mps2.push_back(a + bias + accel_noise(rng));
    drive.input.stationary.push_back(stopped);
    drive.true_speed_mps.push_back(v);
    drive.true_bias_mps2.push_back(bias);
    if (with_gps && k % 40 == 0) {
      const double spike = (k % 4000 == 2000) ? 3.0 : 0.0;
      drive.input.gps_speed.push_back({t, std::max(0.0, v + gps_noise(rng)) + spike});
    }
    v = std::max(0.0, v + a * 0.025);
  }
  return drive;
}

double SpeedRmse(const Drive& drive, const AccelBiasResult& result) {
  double sum = 0.0;
  for (std::size_t k = 0; k < drive.input.time_s.size(); ++k) {
    const double e = result.SpeedAt(drive.input.time_s[k]) - drive.true_speed_mps[k];
    sum += e * e;
  }
  return std::sqrt(sum / drive.input.time_s.size());
}

double BiasRmse(const Drive& drive, const AccelBiasResult& result) {
  double sum = 0.0;
  for (std::size_t k = 0; k < drive.input.time_s.size(); ++k) {
    const double e = result.BiasAt(drive.input.time_s[k]) - drive.true_bias_mps2[k];
    sum += e * e;
  }
  return std::sqrt(sum / drive.input.time_s.size());
}

// The closed-form baseline: integrate the raw accelerometer, clamping at zero.
double IntegratedSpeedRmse(const Drive& drive) {
  double v = 0.0, sum = 0.0;
  for (std::size_t k = 0; k < drive.input.time_s.size(); ++k) {
    const double e = v - drive.true_speed_mps[k];
    sum += e * e;
    v = std::max(0.0, v + drive.input.forward_accel_mps2[k] * 0.025);
  }
  return std::sqrt(sum / drive.input.time_s.size());
}

TEST(AccelBiasFactors, MatchHandValuesAndNumericJacobians) {
  double v0 = 2.0, v1 = 2.5, b = 0.1, r = 0.0;
  // (2.5 - 2.0 - (0.7 - 0.1 * 2.0)) / 0.5 = 0
  SpeedProcessResidual{0.7, 2.0, 0.5}(&v0, &v1, &b, &r);
  EXPECT_NEAR(r, 0.0, 1e-12);
  SpeedProcessResidual{0.3, 2.0, 0.5}(&v0, &v1, &b, &r);  // (0.5 - 0.1) / 0.5
  EXPECT_NEAR(r, 0.8, 1e-12);
  GpsSpeedResidual{0.25, 2.0, 0.2}(&v0, &v1, &r);  // (0.75 * 2 + 0.25 * 2.5 - 2) / 0.2
  EXPECT_NEAR(r, 0.625, 1e-12);
  double negative = -0.1;
  NonNegativeSpeedResidual{0.05}(&negative, &r);
  EXPECT_NEAR(r, 2.0, 1e-12);
  NonNegativeSpeedResidual{0.05}(&v0, &r);
  EXPECT_EQ(r, 0.0);
  std::unique_ptr<ceres::CostFunction> process(SpeedProcessResidual::Create(0.7, 2.0, 0.5));
  testing::ExpectJacobiansMatchNumeric(*process, {{2.0}, {2.5}, {0.1}});
  std::unique_ptr<ceres::CostFunction> gps(GpsSpeedResidual::Create(0.25, 2.0, 0.2));
  testing::ExpectJacobiansMatchNumeric(*gps, {{2.0}, {2.5}});
  std::unique_ptr<ceres::CostFunction> walk(BiasWalkResidual::Create(0.01));
  testing::ExpectJacobiansMatchNumeric(*walk, {{0.1}, {0.12}});
  std::unique_ptr<ceres::CostFunction> zero(ZeroSpeedResidual::Create(0.01));
  testing::ExpectJacobiansMatchNumeric(*zero, {{0.3}});
}

TEST(EstimateSpeedAndBias, RecoversBiasSegmentsAndSpeedWithGps) {
  const Drive drive = MakeDrive(1, true);
  const AccelBiasOptions options;
  const AccelBiasResult result = EstimateSpeedAndBias(drive.input, options);
  const double bias_rmse = BiasRmse(drive, result);
  const double speed_rmse = SpeedRmse(drive, result);
  const double integrated = IntegratedSpeedRmse(drive);
  std::cout << "[ metric ] bias RMSE " << bias_rmse << " m/s^2, speed RMSE " << speed_rmse
            << " m/s (raw integration " << integrated << " m/s), " << result.biases.size()
            << " segments\n";
  EXPECT_LE(bias_rmse, 0.02);
  EXPECT_LE(speed_rmse, 0.1);
  EXPECT_GT(integrated, 10.0 * speed_rmse);
  EXPECT_EQ(result.biases.size(), 9u);  // the first stop, then one per departure (8)
  EXPECT_TRUE(result.unobservable_segments.empty()) << result.message;
  for (const auto& segment : result.biases) EXPECT_LT(segment.sigma_mps2, 0.02);
}

TEST(EstimateSpeedAndBias, StopsAloneDetermineTheBias) {
  const Drive drive = MakeDrive(2, false);
  const AccelBiasOptions options;
  const AccelBiasResult result = EstimateSpeedAndBias(drive.input, options);
  EXPECT_LE(BiasRmse(drive, result), 0.02);
  EXPECT_LE(SpeedRmse(drive, result), 0.3);
}

TEST(EstimateSpeedAndBias, SegmentsWithoutStopOrGpsAreReported) {
  // Fixed 20 s segments without GPS: the segments inside the cruise never see a stop.
  const Drive drive = MakeDrive(3, false);
  AccelBiasOptions options;
  options.bias_model = BiasModel::kFixed;
  options.segment_length_s = 20.0;
  const AccelBiasResult result = EstimateSpeedAndBias(drive.input, options);
  EXPECT_FALSE(result.unobservable_segments.empty()) << result.message;
  EXPECT_LT(result.unobservable_segments.size(), result.biases.size());
  EXPECT_NE(result.message.find("neither a stop nor GPS"), std::string::npos);
}

TEST(EstimateSpeedAndBias, RandomWalkBiasWithGps) {
  const Drive drive = MakeDrive(4, true);
  AccelBiasOptions options;
  options.bias_model = BiasModel::kRandomWalk;
  options.bias_random_walk_mps3_per_sqrt_hz = 0.01;
  options.gps_speed_sigma_mps = 0.1;  // this drive's GPS speed noise (MakeDrive)
  const AccelBiasResult result = EstimateSpeedAndBias(drive.input, options);
  EXPECT_LE(SpeedRmse(drive, result), 0.1);
  std::cout << "[ metric ] random walk: solve " << result.summary.total_time_in_seconds << " s, "
            << result.summary.iterations.size() << " iterations\n";
  EXPECT_LE(BiasRmse(drive, result), 0.05);  // the steps are smoothed over tens of seconds
}

// Two minutes at 40 Hz: 10 s stopped, a reverse (3 s at -0.8 m/s^2, 4 s at -2.4 m/s, 3 s back to
// rest), 10 s stopped, then forward (8 s at +1.5 m/s^2, cruise, 6 s at -2 m/s^2) to a stop; one
// bias 0.1 m/s^2, noise 0.05 m/s^2 per sample; GPS speed |v| + N(0, 0.1^2) at 1 Hz (a magnitude,
// as differenced fixes give).
Drive MakeReversingDrive() {
  std::mt19937 rng(11);
  std::normal_distribution<double> accel_noise(0.0, 0.05), gps_noise(0.0, 0.1);
  Drive drive;
  double v = 0.0;
  for (int k = 0; k < 4800; ++k) {
    const double t = 0.025 * k;
    double a = 0.0;
    if (t >= 10.0 && t < 13.0) a = -0.8;
    if (t >= 17.0 && t < 20.0) a = 0.8;
    if (t >= 30.0 && t < 38.0) a = 1.5;
    if (t >= 100.0 && t < 106.0) a = -2.0;
    const bool stopped = t < 10.0 || (t >= 20.0 && t < 30.0) || t >= 106.0;
    drive.input.time_s.push_back(t);
    drive.input.forward_accel_mps2.push_back(a + 0.1 + accel_noise(rng));
    drive.input.stationary.push_back(stopped);
    drive.true_speed_mps.push_back(v);
    drive.true_bias_mps2.push_back(0.1);
    if (k % 40 == 0) drive.input.gps_speed.push_back({t, std::abs(v) + gps_noise(rng)});
    v = stopped && a == 0.0 ? 0.0 : v + a * 0.025;
  }
  return drive;
}

TEST(EstimateSpeedAndBias, ReversingKeepsANegativeSpeedWithUnsignedGpsSpeed) {
  // GIVEN a drive that reverses before driving forward, GPS speed a magnitude
  const Drive drive = MakeReversingDrive();
  // WHEN solving with the defaults (v free in sign, GPS speed compared with |v|) and with the
  // non-negativity and a signed GPS speed
  AccelBiasOptions options;
  options.gps_speed_sigma_mps = 0.1;
  const AccelBiasResult result = EstimateSpeedAndBias(drive.input, options);
  options.non_negative_speed = true;
  options.gps_speed_unsigned = false;
  const AccelBiasResult forced = EstimateSpeedAndBias(drive.input, options);
  // THEN the default follows the reverse (-2.4 m/s in the middle) and the bias, the forced one
  // does neither
  EXPECT_NEAR(result.SpeedAt(15.0), -2.4, 0.1);
  EXPECT_LT(SpeedRmse(drive, result), 0.05);
  EXPECT_LT(BiasRmse(drive, result), 0.01);
  EXPECT_GT(forced.SpeedAt(15.0), -0.5);
  EXPECT_GT(SpeedRmse(drive, forced), 2.0 * SpeedRmse(drive, result));
}

TEST(EstimateSpeedAndBias, RejectsBadInput) {
  Drive drive = MakeDrive(5, false);
  AccelBiasOptions options;
  options.zero_speed_sigma_mps = 0.0;
  EXPECT_THROW(EstimateSpeedAndBias(drive.input, options), Error);
  options = AccelBiasOptions{};
  drive.input.forward_accel_mps2.pop_back();
  EXPECT_THROW(EstimateSpeedAndBias(drive.input, options), Error);
}

TEST(DetectStationary, FlagsQuietWindows) {
  std::vector<double> t, a;
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 0.02), vibration(0.0, 0.5);
  for (int k = 0; k < 400; ++k) {
    t.push_back(0.025 * k);
    a.push_back(k < 200 ? noise(rng) : vibration(rng));
  }
  const auto flags = DetectStationary(t, a, {}, 1.0, 0.1, 0.02);
  EXPECT_TRUE(flags[100]);
  EXPECT_FALSE(flags[300]);
}

TEST(RoadPitchFactors, MatchHandValuesAndNumericJacobians) {
  double v0 = 2.0, v1 = 2.5, b = 0.1, p0 = 0.2, p1 = 0.4, x_c = 0.3, m = 0.05, r = 0.0;
  // (2.5 - 2.0 - (1.3 + 0.3 * 0.5 - 0.05 * 2.25 * 0.4 - (0.1 + 0.3) * 2.0)) / 0.5
  //   = (0.5 - 0.605) / 0.5 = -0.21
  SpeedPitchProcessResidual{1.3, 0.5, 0.4, 2.0, 0.5}(&v0, &v1, &b, &p0, &p1, &x_c, &m, &r);
  EXPECT_NEAR(r, -0.21, 1e-12);
  double gyro_bias = 0.001, mu = 0.01;
  // (0.4 - 0.2 + 10 (0.01 - 0.001 * 2) - 10 * 0.01 * 1.5) / 0.1 = (0.2 + 0.08 - 0.15) / 0.1
  PitchProcessResidual{0.01, 1.5, 2.0, 10.0, 0.1}(&p0, &p1, &gyro_bias, &mu, &r);
  EXPECT_NEAR(r, 1.3, 1e-12);
  GyroStillResidual{0.004, 2.0, 0.001}(&gyro_bias, &r);  // (0.004 - 0.002) / 0.001
  EXPECT_NEAR(r, 2.0, 1e-12);
  double tau = 0.1;
  // (0.75 * 2 + 0.25 * 2.5 - 0.1 * 0.5 / 0.2 - 2) / 0.2 = (2.125 - 0.25 - 2) / 0.2
  GpsSpeedLatencyResidual{0.25, 0.2, 2.0, 0.2}(&v0, &v1, &tau, &r);
  EXPECT_NEAR(r, -0.625, 1e-12);
  // Unsigned (a GPS speed is |dp| / dt): reversing at -2.125 m/s compares as 2.125.
  double back0 = -2.0, back1 = -2.5;
  GpsSpeedLatencyResidual{0.25, 0.2, 2.0, 0.2, true}(&back0, &back1, &tau, &r);
  EXPECT_NEAR(r, (std::abs(-2.125 + 0.25) - 2.0) / 0.2, 1e-12);
  GpsSpeedResidual{0.25, 2.0, 0.2, true}(&back0, &back1, &r);  // |-2.125| - 2 = 0.125
  EXPECT_NEAR(r, 0.625, 1e-12);
  GpsSpeedResidual{0.25, 2.0, 0.2, false}(&back0, &back1, &r);
  EXPECT_NEAR(r, (-2.125 - 2.0) / 0.2, 1e-12);
  std::unique_ptr<ceres::CostFunction> unsigned_gps(
      GpsSpeedLatencyResidual::Create(0.25, 0.2, 2.0, 0.2, true));
  testing::ExpectJacobiansMatchNumeric(*unsigned_gps, {{-2.0}, {-2.5}, {0.1}});
  std::unique_ptr<ceres::CostFunction> process(
      SpeedPitchProcessResidual::Create(1.3, 0.5, 0.4, 2.0, 0.5));
  testing::ExpectJacobiansMatchNumeric(*process,
                                       {{2.0}, {2.5}, {0.1}, {0.2}, {0.4}, {0.3}, {0.05}});
  std::unique_ptr<ceres::CostFunction> pitch(PitchProcessResidual::Create(0.01, 1.5, 2.0, 10, 0.1));
  testing::ExpectJacobiansMatchNumeric(*pitch, {{0.2}, {0.4}, {0.001}, {0.01}});
  std::unique_ptr<ceres::CostFunction> still(GyroStillResidual::Create(0.004, 2.0, 0.001));
  testing::ExpectJacobiansMatchNumeric(*still, {{0.001}});
  std::unique_ptr<ceres::CostFunction> gps(GpsSpeedLatencyResidual::Create(0.25, 0.2, 2.0, 0.2));
  testing::ExpectJacobiansMatchNumeric(*gps, {{2.0}, {2.5}, {0.1}});
}

TEST(SpeedsFromFixes, DropsAnOutlierFixAndBridgesIt) {
  // East at 10 m/s, one fix a second; the fix at 3 s jumps 18 m off; a 5 s gap at the end.
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 10};
  std::vector<Eigen::Vector2d> p;
  for (double time : t) p.emplace_back(10.0 * time, 0.0);
  p[3] += Eigen::Vector2d(15.0, -10.0);
  std::size_t outliers = 0;
  const std::vector<SpeedFix> speeds = SpeedsFromFixes(t, p, 3.0, 5.0, &outliers);
  EXPECT_EQ(outliers, 1u);
  // (0, 1), (1, 2), (2, 4) bridging the outlier, (4, 5); (5, 10) is longer than 3 s.
  ASSERT_EQ(speeds.size(), 4u);
  const double times[] = {0.5, 1.5, 3.0, 4.5};
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    EXPECT_DOUBLE_EQ(speeds[i].time_s, times[i]);
    EXPECT_NEAR(speeds[i].speed_mps, 10.0, 1e-12);
  }
  // A real turn (90 deg on a 10 m radius over the two spans: the middle fix is 2.9 m off the
  // line of its neighbours) is kept.
  const std::vector<double> turn_t = {0, 1, 2};
  const std::vector<Eigen::Vector2d> turn = {{0, 0}, {7.07, 2.93}, {10, 10}};
  EXPECT_EQ(SpeedsFromFixes(turn_t, turn, 3.0, 5.0).size(), 2u);
  EXPECT_THROW(SpeedsFromFixes(t, turn, 3.0, 5.0), Error);
}

// GPS speeds scattered by 0.7 m/s (as from differenced 1 Hz fixes) instead of the drive's 0.1:
// the re-estimated sigma follows the scatter, and the speed is better than with a 0.2 m/s sigma.
TEST(EstimateSpeedAndBias, GpsSpeedSigmaIsReestimatedFromTheResiduals) {
  Drive drive = MakeDrive(3, true);
  std::mt19937 rng(17);
  std::normal_distribution<double> scatter(0.0, 0.7);
  for (auto& fix : drive.input.gps_speed) fix.speed_mps += scatter(rng);
  AccelBiasOptions options;
  const AccelBiasResult estimated = EstimateSpeedAndBias(drive.input, options);
  options.estimate_gps_speed_sigma = false;
  const AccelBiasResult fixed = EstimateSpeedAndBias(drive.input, options);
  std::cout << "[ metric ] GPS speed sigma " << estimated.gps_speed_sigma_mps
            << " m/s (scatter 0.71): speed RMSE " << SpeedRmse(drive, estimated)
            << " m/s (sigma 0.2: " << SpeedRmse(drive, fixed) << ")\n";
  EXPECT_NEAR(estimated.gps_speed_sigma_mps, 0.71, 0.1);
  EXPECT_DOUBLE_EQ(fixed.gps_speed_sigma_mps, 0.2);
  EXPECT_LT(SpeedRmse(drive, estimated), SpeedRmse(drive, fixed));
  options.gps_speed_sigma_floor_mps = 0.0;
  options.estimate_gps_speed_sigma = true;
  EXPECT_THROW(EstimateSpeedAndBias(drive.input, options), Error);
}

TEST(RoadPitchFactors, BankedRollFromTheLateralAccelerometer) {
  double p0 = 0.2, p1 = 0.4, gyro_bias = 0.001, mu = 0.01, v0 = 8.0, v1 = 10.0, x_c = 0.3, k = 1.0;
  double r = 0.0;
  // Y = 0.01 rad, Z = 0.6 rad, A = 1.5 m/s^2, W = 0.12 rad^2/s, H = 0.02 rad^2/s^2, T = 2 s,
  // g = 10, sigma = 0.1:
  // (0.4 - 0.2 + 10 (0.01 - 0.002) - (1.5 - 9 * 0.12 - 0.3 * 0.02) - 10 * 0.01 * 0.6) / 0.1
  //   = (0.2 + 0.08 - 0.414 - 0.06) / 0.1 = -1.94
  PitchBankProcessResidual{0.01, 0.6, 1.5, 0.12, 0.02, 2.0, 10.0, 0.1}(&p0, &p1, &gyro_bias, &mu,
                                                                       &v0, &v1, &x_c, &k, &r);
  EXPECT_NEAR(r, -1.94, 1e-12);
  k = 0.5;  // (0.2 + 0.08 - 0.207 - 0.06) / 0.1
  PitchBankProcessResidual{0.01, 0.6, 1.5, 0.12, 0.02, 2.0, 10.0, 0.1}(&p0, &p1, &gyro_bias, &mu,
                                                                       &v0, &v1, &x_c, &k, &r);
  EXPECT_NEAR(r, 0.13, 1e-12);
  std::unique_ptr<ceres::CostFunction> bank(
      PitchBankProcessResidual::Create(0.01, 0.6, 1.5, 0.12, 0.02, 2.0, 10.0, 0.1));
  testing::ExpectJacobiansMatchNumeric(
      *bank, {{0.2}, {0.4}, {0.001}, {0.01}, {8.0}, {10.0}, {0.3}, {0.8}});
}

// The stop-and-go drive of MakeDrive on a hilly road: grade theta(t) = 1.5 deg sin(2 pi t / 30 s)
// while moving, so the accelerometer also reads g sin(theta); the pitch gyro reads -theta_dot plus
// a 3e-4 rad/s bias and noise; the GPS speed is 0.1 s late.
TEST(EstimateSpeedAndBias, RoadPitchStateFollowsTheGradeWithTheGyro) {
  Drive drive = MakeDrive(5, true);
  std::mt19937 rng(9);
  std::normal_distribution<double> gyro_noise(0.0, 4e-4);
  PitchGyroInput gyro;
  constexpr double kG = 9.80665, kAmplitude = 1.5 * M_PI / 180.0;
  double theta = 0.0, distance = 0.0;
  std::vector<double> true_grade;
  for (std::size_t k = 0; k < drive.input.time_s.size(); ++k) {
    const double v = drive.true_speed_mps[k];
    const double next = kAmplitude * std::sin(2.0 * M_PI * (distance + v * 0.025) / 300.0);
    gyro.pitch_rate_radps.push_back(-(next - theta) / 0.025 + 3e-4 + gyro_noise(rng));
    gyro.yaw_rate_radps.push_back(0.0);
    drive.input.forward_accel_mps2[k] += kG * std::sin(theta);
    true_grade.push_back(kG * std::sin(theta));
    theta = next;
    distance += v * 0.025;
  }
  for (auto& fix : drive.input.gps_speed) {
    const std::size_t k = static_cast<std::size_t>(std::lround(fix.time_s / 0.025));
    if (k >= 4) fix.speed_mps += drive.true_speed_mps[k - 4] - drive.true_speed_mps[k];
  }
  AccelBiasOptions options;
  const AccelBiasResult with = EstimateSpeedAndBias(drive.input, options, &gyro);
  const AccelBiasResult without = EstimateSpeedAndBias(drive.input, options);
  double grade_sum = 0.0;
  for (std::size_t i = 0; i < with.keyframe_time_s.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(std::lround(with.keyframe_time_s[i] / 0.025));
    const double e = with.road_gravity_mps2[i] - true_grade[std::min(k, true_grade.size() - 1)];
    grade_sum += e * e;
  }
  const double grade_rmse = std::sqrt(grade_sum / with.keyframe_time_s.size());
  std::cout << "[ metric ] road pitch: speed RMSE " << SpeedRmse(drive, with) << " m/s (without "
            << SpeedRmse(drive, without) << "), grade RMSE " << grade_rmse << " m/s^2, GPS latency "
            << with.gps_latency_s << " s\n";
  EXPECT_LT(SpeedRmse(drive, with), 0.05);
  EXPECT_LT(SpeedRmse(drive, with), 0.5 * SpeedRmse(drive, without));
  EXPECT_LT(grade_rmse, 0.03);  // of a 0.26 m/s^2 amplitude
  EXPECT_NEAR(with.gps_latency_s, 0.1, 0.03);
  EXPECT_EQ(with.pitch_gyro_bias_radps.size(), 9u);
  for (double b : with.pitch_gyro_bias_radps) EXPECT_NEAR(b, 3e-4, 1e-4);
}

// A one-minute cruise at 40 Hz whose model is exact (white accelerometer noise of the options'
// density, one constant bias, white GPS speed noise of the options' sigma, no robust loss): the
// propagated variance of a turn-weighted speed functional, g^T Sigma_v g from SpeedCovarianceAlong,
// against the scatter of 300 noise draws.
TEST(EstimateSpeedAndBias, SpeedPosteriorPropagatesToAFunctional) {
  AccelBiasOptions options;
  options.accel_noise_density_mps2_per_sqrt_hz = 0.02;
  options.gps_speed_sigma_mps = 0.5;
  options.estimate_gps_speed_sigma = false;
  options.estimate_gps_latency = false;
  options.gps_loss = {"none", 1.0};
  options.compute_covariance = false;
  options.keep_speed_posterior = true;
  const double dt = 0.025, bias = 0.05;
  std::vector<double> time_s, true_speed;
  for (int k = 0; k < 2400; ++k) {
    time_s.push_back(dt * k);
    true_speed.push_back(10.0 + 2.0 * std::sin(2.0 * M_PI * k * dt / 30.0));
  }
  // The functional: omega-like weights over a 10 s "turn", f = sum_k w_k v(t_k).
  Eigen::MatrixXd weight = Eigen::MatrixXd::Zero(2400, 1);
  double truth = 0.0;
  for (int k = 800; k < 1200; ++k) {
    weight(k, 0) = 0.3 * std::sin(M_PI * (k - 800) / 400.0) * dt;
    truth += weight(k, 0) * true_speed[k];
  }
  std::mt19937 rng(5);
  std::normal_distribution<double> unit(0.0, 1.0);
  const auto draw = [&]() {
    AccelBiasInput input;
    input.time_s = time_s;
    for (int k = 0; k < 2400; ++k) {
      const double accel = (true_speed[std::min(k + 1, 2399)] - true_speed[k]) / dt;
      input.forward_accel_mps2.push_back(
          accel + bias + options.accel_noise_density_mps2_per_sqrt_hz / std::sqrt(dt) * unit(rng));
      if (k % 40 == 20)
        input.gps_speed.push_back(
            {time_s[k], true_speed[k] + options.gps_speed_sigma_mps * unit(rng)});
    }
    return EstimateSpeedAndBias(input, options);
  };
  const AccelBiasResult first = draw();
  ASSERT_TRUE(first.speed_posterior);
  const double propagated = first.SpeedCovarianceAlong(time_s, weight)(0, 0);
  double sum = 0.0, sum_sq = 0.0;
  const int runs = 300;
  for (int run = 0; run < runs; ++run) {
    const AccelBiasResult r = run == 0 ? first : draw();
    double f = 0.0;
    for (int k = 0; k < 2400; ++k) f += weight(k, 0) * r.SpeedAt(time_s[k]);
    sum += f - truth, sum_sq += (f - truth) * (f - truth);
  }
  const double mean = sum / runs, scatter = sum_sq / runs - mean * mean;
  std::cout << "[ metric ] speed functional: propagated sigma " << std::sqrt(propagated)
            << ", Monte Carlo " << std::sqrt(scatter) << " (mean " << mean << ")\n";
  EXPECT_NEAR(std::sqrt(propagated), std::sqrt(scatter), 0.1 * std::sqrt(scatter));
  EXPECT_LT(std::abs(mean), 3.0 * std::sqrt(propagated / runs) + 1e-9);
  EXPECT_THROW(first.SpeedCovarianceAlong({0.0}, weight), Error);
  AccelBiasResult without = first;
  without.speed_posterior.reset();
  EXPECT_THROW(without.SpeedCovarianceAlong(time_s, weight), Error);
}

}  // namespace
}  // namespace nav::solvers
