// Report steps 4-10 on inputs with known answers: constant-rate turns, a drive with known stops,
// straight GPS lines, a smooth yaw-rate profile with a known lever arm.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/synthetic_drive.h"
#include "nav/closed_form/dead_reckoning.h"
#include "nav/closed_form/heading.h"
#include "nav/closed_form/series.h"
#include "nav/closed_form/velocity.h"
#include "nav/core/frames.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {
namespace {

using testing::MakeSyntheticDrive;
using testing::Segment;
using testing::SyntheticOptions;

TEST(GyroYawTest, ConstantRateTurnIntegratesExactly) {
  // GIVEN 0.1 rad/s for 10 s at 40 Hz, starting at 0.5 rad
  std::vector<double> t, w;
  for (int k = 0; k <= 400; ++k) {
    t.push_back(k / 40.0);
    w.push_back(0.1);
  }
  const std::vector<double> yaw = GyroYaw(t, w, 0.5);
  EXPECT_NEAR(yaw.back(), 1.5, 1e-12);
  EXPECT_NEAR(yaw[200], 1.0, 1e-12);
}

struct YawInputs {
  std::vector<double> t, truth, gyro, mag;
};

// True yaw turning at 0.05 rad/s; gyro yaw with a 0.01 rad/s bias; magnetometer yaw with a
// 0.1 rad alternating error (high-frequency noise).
YawInputs MakeYawInputs() {
  YawInputs in;
  for (int k = 0; k <= 40 * 300; ++k) {
    const double t = k / 40.0;
    in.t.push_back(t);
    in.truth.push_back(0.05 * t);
    in.gyro.push_back(0.05 * t + 0.01 * t);
    in.mag.push_back(0.05 * t + (k % 2 ? 0.1 : -0.1));
  }
  return in;
}

TEST(ComplementaryFilterTest, ReportBlendIsTheWeightedSum) {
  const YawInputs in = MakeYawInputs();
  const ComplementaryResult r = ComplementaryFilter(in.t, in.gyro, in.mag, ComplementaryOptions{});
  for (std::size_t k = 0; k < in.t.size(); k += 997) {
    EXPECT_NEAR(r.yaw_enu_rad[k], 0.8 * in.gyro[k] + 0.2 * in.mag[k], 1e-12);
  }
  // Its weakness: the gyro bias passes with weight alpha, so the error grows without bound.
  EXPECT_NEAR(r.yaw_enu_rad.back() - in.truth.back(),
              0.8 * 0.01 * 300.0 + 0.2 * (in.mag.back() - in.truth.back()), 1e-9);
}

TEST(ComplementaryFilterTest, FirstOrderFilterBoundsTheGyroDriftAndSmoothsTheMagnetometer) {
  const YawInputs in = MakeYawInputs();
  ComplementaryOptions options;
  options.mode = ComplementaryMode::kFirstOrder;
  options.cutoff_hz = 0.01;  // tau = 15.9 s
  const ComplementaryResult r = ComplementaryFilter(in.t, in.gyro, in.mag, options);
  // Steady state of a first-order CF with a gyro rate bias b: error = b * tau.
  const double tau = signal::TimeConstantFromCutoff(0.01);
  EXPECT_NEAR(r.yaw_enu_rad.back() - in.truth.back(), 0.01 * tau, 0.01);
  // The 0.1 rad alternating magnetometer error is attenuated by the low-pass.
  double worst = 0.0;
  for (std::size_t k = in.t.size() - 400; k < in.t.size(); ++k) {
    worst = std::max(worst, std::fabs(r.yaw_enu_rad[k] - in.truth[k] - 0.01 * tau));
  }
  EXPECT_LT(worst, 0.01);
  // And the parts add up to the output.
  for (std::size_t k = 0; k < in.t.size(); k += 1001) {
    EXPECT_NEAR(r.gyro_part_rad[k] + r.mag_part_rad[k], r.yaw_enu_rad[k], 1e-12);
  }
}

TEST(ComplementaryFilterTest, CoastsOnTheGyroWithoutMagnetometer) {
  YawInputs in = MakeYawInputs();
  for (std::size_t k = 100; k < in.mag.size(); ++k) in.mag[k] = kNaN;
  ComplementaryOptions options;
  options.mode = ComplementaryMode::kFirstOrder;
  const ComplementaryResult r = ComplementaryFilter(in.t, in.gyro, in.mag, options);
  EXPECT_NEAR(r.yaw_enu_rad.back() - r.yaw_enu_rad[200], in.gyro.back() - in.gyro[200], 1e-9);
}

TEST(GpsVelocityTest, StraightLineAtConstantSpeed) {
  // GIVEN fixes every second moving 10 m/s towards north-east
  GpsArrays gps;
  for (int k = 0; k < 10; ++k) {
    gps.t_s.push_back(k);
    gps.east_m.push_back(10.0 * k * std::cos(kPi / 4));
    gps.north_m.push_back(10.0 * k * std::sin(kPi / 4));
  }
  const GpsVelocityResult v = GpsVelocity(gps);
  ASSERT_EQ(v.t_s.size(), 9u);
  EXPECT_DOUBLE_EQ(v.t_s[0], 0.5);  // stamped at the midpoint
  for (std::size_t k = 0; k < v.t_s.size(); ++k) {
    EXPECT_NEAR(v.speed_mps[k], 10.0, 1e-9);
    EXPECT_NEAR(v.course_enu_rad[k], kPi / 4, 1e-9);
  }
}

// A drive with known stops: 20 s rest, accelerate, cruise, brake, 15 s stop, accelerate, cruise,
// brake, 20 s rest; the accelerometer has a bias that changes at the second stop.
testing::SyntheticDrive MakeStopAndGo(double bias) {
  SyntheticOptions o;
  o.accel_x_bias_mps2 = bias;
  o.accel_noise_mps2 = 0.03;
  o.gyro_noise_radps = 0.002;
  o.gps_noise_m = 0.0;
  const std::vector<Segment> segments = {{20.0, 0.0, 0.0}, {5.0, 2.0, 0.0},  {30.0, 0.0, 0.0},
                                         {5.0, -2.0, 0.0}, {15.0, 0.0, 0.0}, {4.0, 2.5, 0.0},
                                         {30.0, 0.0, 0.0}, {4.0, -2.5, 0.0}, {20.0, 0.0, 0.0}};
  return MakeSyntheticDrive(segments, o);
}

TEST(StationaryTest, FindsTheKnownStops) {
  const auto synthetic = MakeStopAndGo(0.0);
  const ImuArrays imu = ExtractImu(synthetic.drive.imu, synthetic.drive.imu.samples[0].time_ns);
  const GpsVelocityResult gps_v =
      GpsVelocity(ExtractGps(synthetic.drive.gps, synthetic.drive.imu.samples[0].time_ns));
  const StationaryResult s = DetectStationary(imu, &gps_v, StationaryOptions{});
  ASSERT_EQ(s.windows.size(), 3u);
  EXPECT_TRUE(s.used_gps);
  // Stops: [0, 20), [60, 75), [113, 133) s (within the moving window and GPS resolution).
  const double expected[3][2] = {{0.0, 20.0}, {60.0, 75.0}, {113.0, 133.0}};
  for (int w = 0; w < 3; ++w) {
    EXPECT_NEAR(imu.t_s[s.windows[w].begin], expected[w][0], 1.6) << "window " << w;
    EXPECT_NEAR(imu.t_s[s.windows[w].end - 1], expected[w][1], 1.6) << "window " << w;
  }
}

TEST(ForwardVelocityTest, RemovesOffsetAndWindowBiasesAtTheKnownStops) {
  // GIVEN an accelerometer bias of 0.15 m/s^2
  const auto synthetic = MakeStopAndGo(0.15);
  const TimeNs t0 = synthetic.drive.imu.samples[0].time_ns;
  const ImuArrays imu = ExtractImu(synthetic.drive.imu, t0);
  const GpsVelocityResult gps_v = GpsVelocity(ExtractGps(synthetic.drive.gps, t0));
  const StationaryResult s = DetectStationary(imu, &gps_v, StationaryOptions{});
  // WHEN the forward speed is estimated
  const ForwardVelocityResult v = ForwardVelocity(imu, s, ForwardVelocityOptions{});
  // THEN the offset is the bias, the raw integral drifts by bias * T, and the final speed follows
  // the truth (10 m/s cruise) and is zero at the stops
  EXPECT_NEAR(v.accel_offset_mps2, 0.15, 0.01);
  EXPECT_TRUE(v.pitch_from_onboard);
  EXPECT_GT(v.speed_raw_mps.back(), 0.15 * 120.0);
  std::vector<double> error;
  for (std::size_t k = 0; k < imu.size(); ++k)
    error.push_back(v.speed_mps[k] - synthetic.truth.speed_mps[k]);
  EXPECT_LT(signal::Rms(error), 0.3);
  EXPECT_NEAR(v.speed_mps[static_cast<std::size_t>(45 * 40)], 10.0, 0.5);
  EXPECT_NEAR(v.speed_mps[static_cast<std::size_t>(68 * 40)], 0.0, 0.05);
  EXPECT_NEAR(v.speed_mps.back(), 0.0, 0.05);
  for (double speed : v.speed_mps) ASSERT_GE(speed, 0.0);
}

TEST(ForwardVelocityTest, WithoutWindowCorrectionsAResidualBiasAccumulates) {
  // A bias that appears after the first stop (larger than the vibration threshold, which hides
  // smaller ones at rest and at constant speed) is only followed by the window-by-window
  // corrections.
  auto synthetic = MakeStopAndGo(0.0);
  for (auto& sample : synthetic.drive.imu.samples) {
    const double t = NanosToSeconds(sample.time_ns - synthetic.drive.imu.samples[0].time_ns);
    if (t > 30.0) sample.accel_mps2.x() += 0.4;  // bias appears after the first stop
  }
  const TimeNs t0 = synthetic.drive.imu.samples[0].time_ns;
  const ImuArrays imu = ExtractImu(synthetic.drive.imu, t0);
  const GpsVelocityResult gps_v = GpsVelocity(ExtractGps(synthetic.drive.gps, t0));
  const StationaryResult s = DetectStationary(imu, &gps_v, StationaryOptions{});
  ForwardVelocityOptions plain;
  plain.offset_source = OffsetSource::kNone;
  plain.remove_window_accel_bias = false;
  plain.remove_window_velocity = false;
  const ForwardVelocityResult without = ForwardVelocity(imu, s, plain);
  ForwardVelocityOptions with_windows;
  with_windows.offset_source = OffsetSource::kNone;
  const ForwardVelocityResult with = ForwardVelocity(imu, s, with_windows);
  EXPECT_GT(without.speed_mps.back(), 30.0);  // 0.4 m/s^2 over 100 s
  EXPECT_LT(with.speed_mps.back(), 0.1);
  ASSERT_EQ(with.window_accel_bias_mps2.size(), 3u);
  EXPECT_NEAR(with.window_accel_bias_mps2[1], 0.4, 0.02);
}

TEST(PitchTest, AccelerometerPitchAtRestAlignsTheForwardAxis) {
  // A nose-up mounting of 5 degrees: at rest f = g (sin p, 0, cos p).
  auto synthetic = MakeStopAndGo(0.0);
  const double p = 5.0 * kDegToRad;
  for (auto& sample : synthetic.drive.imu.samples) {
    const Eigen::Vector3d f = sample.accel_mps2;
    sample.accel_mps2.x() = std::cos(p) * f.x() + std::sin(p) * f.z();
    sample.accel_mps2.z() = -std::sin(p) * f.x() + std::cos(p) * f.z();
    sample.onboard.pitch_rad = kNaN;
  }
  const TimeNs t0 = synthetic.drive.imu.samples[0].time_ns;
  const ImuArrays imu = ExtractImu(synthetic.drive.imu, t0);
  const StationaryResult s = DetectStationary(imu, nullptr, StationaryOptions{});
  const ForwardVelocityResult v = ForwardVelocity(imu, s, ForwardVelocityOptions{});
  EXPECT_FALSE(v.pitch_from_onboard);
  EXPECT_NEAR(v.mean_pitch_rad, p, 0.2 * kDegToRad);
  EXPECT_NEAR(v.accel_offset_mps2, kStandardGravityMps2 * std::sin(p) * std::cos(p), 0.01);
}

TEST(LeverArmTest, RecoversXcOnASmoothYawRateAndShowsItsFragility) {
  // GIVEN omega = 0.3 sin(0.5 t), Xdot = 10 m/s, x_c = 0.35 m: y = omega Xdot + omegadot x_c
  ImuArrays imu;
  std::vector<double> speed;
  for (int k = 0; k < 40 * 120; ++k) {
    const double t = k / 40.0;
    imu.t_s.push_back(t);
    imu.gyro_z_radps.push_back(0.3 * std::sin(0.5 * t));
    imu.accel_y_mps2.push_back(0.3 * std::sin(0.5 * t) * 10.0 + 0.15 * std::cos(0.5 * t) * 0.35);
    speed.push_back(10.0);
  }
  LateralResult lateral = LateralCheck(imu, speed);
  LeverArmResult clean = LeverArm(imu, lateral, LeverArmOptions{});
  EXPECT_NEAR(clean.x_c_m, 0.35, 1e-3);
  EXPECT_NEAR(clean.least_squares_m, 0.35, 1e-4);
  EXPECT_EQ(clean.count, imu.size());
  EXPECT_NEAR(lateral.rms_difference_mps2, 0.15 * 0.35 / std::sqrt(2.0), 1e-3);
  // WHEN 0.05 m/s^2 of noise is added to y_obs
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (double& y : imu.accel_y_mps2) y += noise(rng);
  lateral = LateralCheck(imu, speed);
  const LeverArmResult noisy = LeverArm(imu, lateral, LeverArmOptions{});
  // THEN the least-squares fit stays close while the per-sample ratios spread widely
  EXPECT_NEAR(noisy.least_squares_m, 0.35, 0.03);
  EXPECT_GT(noisy.std_m, 1.0);
}

TEST(RigidFitTest, RecoversRotationAndOffset) {
  std::vector<double> px, py, qx, qy;
  const double phi = 115.0 * kDegToRad;
  for (int k = 0; k < 20; ++k) {
    px.push_back(3.0 * k);
    py.push_back(0.1 * k * k);
    qx.push_back(std::cos(phi) * px.back() - std::sin(phi) * py.back() + 4.0);
    qy.push_back(std::sin(phi) * px.back() + std::cos(phi) * py.back() - 2.0);
  }
  const Rigid2d fit = FitRigid2d(px, py, qx, qy);
  EXPECT_NEAR(fit.rotation_rad, phi, 1e-9);
  EXPECT_NEAR(fit.tx, 4.0, 1e-9);
  EXPECT_NEAR(fit.ty, -2.0, 1e-9);
}

TEST(DeadReckoningTest, EstimatedAlignmentReplacesTheHandPickedAngle) {
  // GIVEN a drive whose yaw estimate is off by a constant 40 degrees (declination + mounting)
  SyntheticOptions o;
  o.initial_yaw_rad = 1.0;
  const auto synthetic = MakeSyntheticDrive(testing::CityDrive(4.0), o);
  const TimeNs t0 = synthetic.drive.imu.samples[0].time_ns;
  const ImuArrays imu = ExtractImu(synthetic.drive.imu, t0);
  const GpsArrays gps = ExtractGps(synthetic.drive.gps, t0);
  const GpsVelocityResult gps_v = GpsVelocity(gps);
  std::vector<double> yaw = synthetic.truth.yaw_rad;
  for (double& y : yaw) y += 40.0 * kDegToRad;
  // WHEN dead-reckoned with the true speed and aligned on the first 20 s of moving GPS
  DeadReckoningOptions options;
  options.alignment_duration_s = 20.0;
  const DeadReckoningResult dr =
      DeadReckoning(imu.t_s, yaw, synthetic.truth.speed_mps, &gps, &gps_v, options);
  // THEN the rotation undoes the 40 degrees and the aligned track lies on GPS
  ASSERT_TRUE(dr.aligned);
  EXPECT_NEAR(dr.rotation_rad * kRadToDeg, -40.0, 0.5);
  EXPECT_NEAR(dr.alignment_start_s, 10.0, 1.01);
  const std::vector<double> e = signal::InterpolateAt(imu.t_s, dr.east_aligned_m, gps.t_s);
  const std::vector<double> n = signal::InterpolateAt(imu.t_s, dr.north_aligned_m, gps.t_s);
  double worst = 0.0;
  for (std::size_t i = 0; i < gps.size(); ++i) {
    worst = std::max(worst, std::hypot(e[i] - gps.east_m[i], n[i] - gps.north_m[i]));
  }
  EXPECT_LT(worst, 2.0);
  // The report's fixed angle is an option too.
  options.alignment = AlignmentMode::kFixedAngle;
  const DeadReckoningResult fixed =
      DeadReckoning(imu.t_s, yaw, synthetic.truth.speed_mps, &gps, &gps_v, options);
  EXPECT_NEAR(fixed.rotation_rad * kRadToDeg, 115.0, 1e-9);
}

}  // namespace
}  // namespace nav::closed_form
