// ClosedFormOptions::threads: the pipeline on two threads gives, bit for bit, what it gives on
// one (every series, constant and warning), for option variants that take every branch of the
// lane split, and the two-thread extraction equals the one-thread one (also when it must fall
// back because a sample has to be dropped).
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "closed_form/city_drive.h"
#include "nav/closed_form/lanes.h"
#include "nav/closed_form/pipeline.h"
#include "nav/core/error.h"

namespace nav::closed_form {
namespace {

// Bitwise equality, NaN equal to NaN.
void ExpectSameBits(double a, double b, const std::string& what) {
  EXPECT_EQ(0, std::memcmp(&a, &b, sizeof(double))) << what << ": " << a << " vs " << b;
}

void ExpectSameBits(const std::vector<double>& a, const std::vector<double>& b,
                    const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(0, std::memcmp(&a[k], &b[k], sizeof(double)))
        << what << " sample " << k << ": " << a[k] << " vs " << b[k];
  }
}

void ExpectSameImu(const ImuArrays& a, const ImuArrays& b, const std::string& what) {
  ExpectSameBits(a.t_s, b.t_s, what + ".t_s");
  ExpectSameBits(a.accel_x_mps2, b.accel_x_mps2, what + ".accel_x");
  ExpectSameBits(a.accel_y_mps2, b.accel_y_mps2, what + ".accel_y");
  ExpectSameBits(a.accel_z_mps2, b.accel_z_mps2, what + ".accel_z");
  ExpectSameBits(a.gyro_x_radps, b.gyro_x_radps, what + ".gyro_x");
  ExpectSameBits(a.gyro_y_radps, b.gyro_y_radps, what + ".gyro_y");
  ExpectSameBits(a.gyro_z_radps, b.gyro_z_radps, what + ".gyro_z");
  ExpectSameBits(a.gyro_norm_radps, b.gyro_norm_radps, what + ".gyro_norm");
  ExpectSameBits(a.mag_x_tesla, b.mag_x_tesla, what + ".mag_x");
  ExpectSameBits(a.mag_y_tesla, b.mag_y_tesla, what + ".mag_y");
  ExpectSameBits(a.onboard_yaw_enu_rad, b.onboard_yaw_enu_rad, what + ".onboard_yaw");
  ExpectSameBits(a.onboard_pitch_rad, b.onboard_pitch_rad, what + ".onboard_pitch");
  ExpectSameBits(a.median_dt_s, b.median_dt_s, what + ".median_dt");
}

// Every output of the pipeline.
void ExpectSameResult(const ClosedFormResult& a, const ClosedFormResult& b) {
  EXPECT_EQ(a.t0_ns, b.t0_ns);
  EXPECT_EQ(a.calibrated, b.calibrated);
  ExpectSameImu(a.circles, b.circles, "circles");
  const MagCalibrationResult &ca = a.calibration, &cb = b.calibration;
  ExpectSameBits(ca.hard_iron.x_tesla, cb.hard_iron.x_tesla, "hard_iron.x");
  ExpectSameBits(ca.hard_iron.y_tesla, cb.hard_iron.y_tesla, "hard_iron.y");
  ExpectSameBits(ca.soft_iron.x_tesla, cb.soft_iron.x_tesla, "soft_iron.x");
  ExpectSameBits(ca.soft_iron.y_tesla, cb.soft_iron.y_tesla, "soft_iron.y");
  ExpectSameBits(ca.calibration.center_x_tesla, cb.calibration.center_x_tesla, "center_x");
  ExpectSameBits(ca.calibration.center_y_tesla, cb.calibration.center_y_tesla, "center_y");
  ExpectSameBits(ca.calibration.theta_rad, cb.calibration.theta_rad, "theta");
  ExpectSameBits(ca.calibration.sigma, cb.calibration.sigma, "sigma");
  ExpectSameImu(a.imu, b.imu, "imu");
  ExpectSameBits(a.gps.t_s, b.gps.t_s, "gps.t_s");
  ExpectSameBits(a.gps.east_m, b.gps.east_m, "gps.east");
  ExpectSameBits(a.gps.north_m, b.gps.north_m, "gps.north");
  ExpectSameBits(a.imu_rate_hz, b.imu_rate_hz, "imu_rate");
  ExpectSameBits(a.gps_rate_hz, b.gps_rate_hz, "gps_rate");
  EXPECT_EQ(a.has_mag, b.has_mag);
  EXPECT_EQ(a.has_onboard, b.has_onboard);
  ExpectSameBits(a.mag_yaw.raw_yaw_enu_rad, b.mag_yaw.raw_yaw_enu_rad, "raw_yaw");
  ExpectSameBits(a.mag_yaw.calibrated_yaw_enu_rad, b.mag_yaw.calibrated_yaw_enu_rad, "cal_yaw");
  ExpectSameBits(a.mag_yaw.calibrated_x_tesla, b.mag_yaw.calibrated_x_tesla, "cal_x");
  ExpectSameBits(a.mag_yaw.calibrated_y_tesla, b.mag_yaw.calibrated_y_tesla, "cal_y");
  ExpectSameBits(a.initial_yaw_rad, b.initial_yaw_rad, "initial_yaw");
  ExpectSameBits(a.gyro_yaw_rad, b.gyro_yaw_rad, "gyro_yaw");
  ExpectSameBits(a.complementary.yaw_enu_rad, b.complementary.yaw_enu_rad, "cf");
  ExpectSameBits(a.complementary.gyro_part_rad, b.complementary.gyro_part_rad, "cf.gyro");
  ExpectSameBits(a.complementary.mag_part_rad, b.complementary.mag_part_rad, "cf.mag");
  ExpectSameBits(a.onboard_yaw_rad, b.onboard_yaw_rad, "onboard_yaw");
  ExpectSameBits(a.stationary.accel_std_mps2, b.stationary.accel_std_mps2, "accel_std");
  ExpectSameBits(a.stationary.gyro_std_radps, b.stationary.gyro_std_radps, "gyro_std");
  ExpectSameBits(a.stationary.gps_speed_mps, b.stationary.gps_speed_mps, "gps_speed");
  EXPECT_EQ(a.stationary.stationary, b.stationary.stationary);
  ASSERT_EQ(a.stationary.windows.size(), b.stationary.windows.size());
  for (std::size_t w = 0; w < a.stationary.windows.size(); ++w) {
    EXPECT_EQ(a.stationary.windows[w].begin, b.stationary.windows[w].begin);
    EXPECT_EQ(a.stationary.windows[w].end, b.stationary.windows[w].end);
  }
  const ForwardVelocityResult &fa = a.forward_velocity, &fb = b.forward_velocity;
  ExpectSameBits(fa.mean_pitch_rad, fb.mean_pitch_rad, "mean_pitch");
  ExpectSameBits(fa.accel_offset_mps2, fb.accel_offset_mps2, "accel_offset");
  ExpectSameBits(fa.accel_aligned_mps2, fb.accel_aligned_mps2, "accel_aligned");
  ExpectSameBits(fa.accel_corrected_mps2, fb.accel_corrected_mps2, "accel_corrected");
  ExpectSameBits(fa.speed_raw_mps, fb.speed_raw_mps, "speed_raw");
  ExpectSameBits(fa.speed_offset_mps, fb.speed_offset_mps, "speed_offset");
  ExpectSameBits(fa.speed_mps, fb.speed_mps, "speed");
  ExpectSameBits(fa.window_accel_bias_mps2, fb.window_accel_bias_mps2, "window_bias");
  ExpectSameBits(fa.window_speed_offset_mps, fb.window_speed_offset_mps, "window_offset");
  ExpectSameBits(a.gps_velocity.t_s, b.gps_velocity.t_s, "gps_velocity.t");
  ExpectSameBits(a.gps_velocity.speed_mps, b.gps_velocity.speed_mps, "gps_velocity.speed");
  ExpectSameBits(a.gps_velocity.course_enu_rad, b.gps_velocity.course_enu_rad, "course");
  ExpectSameBits(a.lateral.omega_xdot_mps2, b.lateral.omega_xdot_mps2, "omega_xdot");
  ExpectSameBits(a.lateral.omega_dot_radps2, b.lateral.omega_dot_radps2, "omega_dot");
  ExpectSameBits(a.lateral.rms_difference_mps2, b.lateral.rms_difference_mps2, "lateral_rms");
  ExpectSameBits(a.lever_arm.x_c_samples_m, b.lever_arm.x_c_samples_m, "x_c_samples");
  ExpectSameBits(a.lever_arm.x_c_m, b.lever_arm.x_c_m, "x_c");
  ExpectSameBits(a.lever_arm.std_m, b.lever_arm.std_m, "x_c std");
  ExpectSameBits(a.lever_arm.median_m, b.lever_arm.median_m, "x_c median");
  ExpectSameBits(a.lever_arm.least_squares_m, b.lever_arm.least_squares_m, "x_c ls");
  EXPECT_EQ(a.lever_arm.count, b.lever_arm.count);
  EXPECT_EQ(a.dead_reckoning_yaw_source, b.dead_reckoning_yaw_source);
  const DeadReckoningResult &da = a.dead_reckoning, &db = b.dead_reckoning;
  ExpectSameBits(da.ve_mps, db.ve_mps, "ve");
  ExpectSameBits(da.vn_mps, db.vn_mps, "vn");
  ExpectSameBits(da.east_m, db.east_m, "east");
  ExpectSameBits(da.north_m, db.north_m, "north");
  ExpectSameBits(da.east_aligned_m, db.east_aligned_m, "east_aligned");
  ExpectSameBits(da.north_aligned_m, db.north_aligned_m, "north_aligned");
  ExpectSameBits(da.rotation_rad, db.rotation_rad, "rotation");
  ExpectSameBits(da.offset_east_m, db.offset_east_m, "offset_east");
  ExpectSameBits(da.offset_north_m, db.offset_north_m, "offset_north");
  EXPECT_EQ(da.aligned, db.aligned);
  ASSERT_EQ(a.warnings.size(), b.warnings.size());
  for (std::size_t w = 0; w < a.warnings.size(); ++w) {
    EXPECT_EQ(a.warnings[w].code, b.warnings[w].code);
    EXPECT_EQ(a.warnings[w].message, b.warnings[w].message);
  }
}

const CityDrives& City() { return City12Minutes(); }

// One run per thread count (two runs on two threads into one reused result, as a sweep does);
// all three must agree.
void ExpectThreadCountsAgree(ClosedFormOptions options, const Drive* circles, const Drive& drive) {
  options.threads = 1;
  ClosedFormResult one;
  ClosedFormPipeline(options).Run(circles, drive, &one);
  options.threads = 2;
  ClosedFormResult two;
  ClosedFormPipeline(options).Run(circles, drive, &two);
  ExpectSameResult(one, two);
  ClosedFormPipeline(options).Run(circles, drive, &two);
  ExpectSameResult(one, two);
}

TEST(PipelineThreads, DefaultOptionsBitIdentical) {
  ExpectThreadCountsAgree(ClosedFormOptions{}, &City().circles.drive, City().drive.drive);
}

TEST(PipelineThreads, OptionVariantsBitIdentical) {
  ClosedFormOptions first_order;
  first_order.complementary.mode = ComplementaryMode::kFirstOrder;
  first_order.soft_iron.angle_rule = SoftIronAngleRule::kAtan2;
  first_order.dead_reckoning.alignment = AlignmentMode::kFixedAngle;
  ExpectThreadCountsAgree(first_order, &City().circles.drive, City().drive.drive);
  ClosedFormOptions onboard;
  onboard.dead_reckoning_yaw = DeadReckoningYaw::kOnboard;
  onboard.forward_velocity.pitch_source = PitchSource::kAccelerometer;
  onboard.initial_yaw = InitialYawSource::kZero;
  ExpectThreadCountsAgree(onboard, nullptr, City().drive.drive);
}

TEST(PipelineThreads, WithoutMagnetometerGpsOrOnboardBitIdentical) {
  // No magnetometer: the onboard yaw is unwrapped in the heading lane (initial yaw from it).
  Drive no_mag = City().drive.drive;
  for (ImuSample& s : no_mag.imu.samples) s.mag_tesla.setConstant(kNaN);
  ExpectThreadCountsAgree(ClosedFormOptions{}, &City().circles.drive, no_mag);
  // No GPS, no onboard attitude, dead reckoning asked to use the onboard yaw (warned).
  Drive bare = City().drive.drive;
  bare.gps.fixes.clear();
  for (ImuSample& s : bare.imu.samples) s.onboard = OnboardAttitude{};
  ClosedFormOptions onboard;
  onboard.dead_reckoning_yaw = DeadReckoningYaw::kOnboard;
  ExpectThreadCountsAgree(onboard, &City().circles.drive, bare);
}

TEST(PipelineThreads, SampleToDropBitIdentical) {
  // Repeated time stamps (one at the split point of the two-thread extraction, one in each half):
  // the extraction falls back to the one-pass form that drops them.
  Drive repeated = City().drive.drive;
  std::vector<ImuSample>& samples = repeated.imu.samples;
  const std::size_t n = samples.size();
  for (std::size_t k : {n / 4, n / 2, 3 * n / 4}) samples[k].time_ns = samples[k - 1].time_ns;
  ExpectThreadCountsAgree(ClosedFormOptions{}, &City().circles.drive, repeated);
  ClosedFormResult result;
  ClosedFormPipeline(ClosedFormOptions{}).Run(&City().circles.drive, repeated, &result);
  EXPECT_EQ(result.imu.size(), n - 3);
}

TEST(PipelineThreads, ExtractionHalvesEqualOnePass) {
  const ImuSeries& imu = City().drive.drive.imu;
  const ImuArrays one = ExtractImu(imu, imu.samples.front().time_ns);
  ImuArrays two;
  ExtractImuColumns(imu, imu.samples.front().time_ns, 2, &two);
  SetMedianInterval(&two);
  ExpectSameImu(one, two, "extraction");
  EXPECT_GT(one.size(), 8192u) << "the drive must be long enough for the two-thread extraction";
}

TEST(PipelineThreads, ErrorsAreTheOneThreadErrors) {
  // A step's error on either lane reaches the caller as with one thread.
  ClosedFormOptions bad;
  bad.complementary.alpha = 2.0;  // heading lane
  for (int threads : {1, 2}) {
    bad.threads = threads;
    ClosedFormResult result;
    try {
      ClosedFormPipeline(bad).Run(&City().circles.drive, City().drive.drive, &result);
      ADD_FAILURE() << "no error with " << threads << " threads";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "complementary filter: alpha must lie in [0, 1]");
    }
  }
}

TEST(PipelineThreads, RunTwoLanesRethrowsFirstLaneFirst) {
  for (int threads : {1, 2}) {
    int second_ran = 0;
    try {
      RunTwoLanes(
          threads, [] { throw Error("first"); },
          [&] {
            ++second_ran;
            throw Error("second");
          });
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "first") << threads << " threads";
    }
    // With one thread the second lane never starts; with two it ran to its end.
    EXPECT_EQ(second_ran, threads == 1 ? 0 : 1);
  }
}

TEST(PipelineThreads, CpuTimesAreReported) {
  ClosedFormOptions options;
  options.threads = 2;
  ClosedFormResult result;
  PipelineCpu cpu;
  ClosedFormPipeline(options).Run(&City().circles.drive, City().drive.drive, &result, &cpu);
  EXPECT_GT(cpu.heading_speed.first_s, 0.0);
  EXPECT_GT(cpu.heading_speed.second_s, 0.0);
  EXPECT_GT(cpu.total_s, cpu.CriticalPathS());
  EXPECT_GE(cpu.CriticalPathS(), cpu.heading_speed.first_s);
  EXPECT_GE(DefaultPipelineThreads(), 1);
  EXPECT_LE(DefaultPipelineThreads(), 2);
}

}  // namespace
}  // namespace nav::closed_form
