// The pipeline computes several series in fused single passes (docs/benchmarks-history.md,
// "Closed-form pipeline"); each must equal, bit for bit, the series of the one-purpose function it
// replaces.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "closed_form/city_drive.h"
#include "nav/closed_form/pipeline.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {
namespace {

// Bitwise equality, NaN equal to NaN.
void ExpectSameBits(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(0, std::memcmp(&a[k], &b[k], sizeof(double)))
        << "sample " << k << ": " << a[k] << " vs " << b[k];
  }
}

struct DriveRun {
  const testing::SyntheticDrive &circles, &drive;
  ClosedFormResult result;
};

const DriveRun& CityRun() {
  static const DriveRun run = [] {
    const CityDrives& city = City12Minutes();
    DriveRun r{city.circles, city.drive, {}};
    ClosedFormPipeline(ClosedFormOptions{}).Run(&r.circles.drive, r.drive.drive, &r.result);
    return r;
  }();
  return run;
}

TEST(FusedPasses, MedianIntervalOfExtraction) {
  const ClosedFormResult& r = CityRun().result;
  EXPECT_EQ(r.imu.median_dt_s, signal::MedianInterval(r.imu.t_s));
  EXPECT_GT(r.imu.median_dt_s, 0.0);
}

TEST(FusedPasses, StationaryStdDevsEqualMovingStdDev) {
  const ClosedFormResult& r = CityRun().result;
  const std::size_t half = static_cast<std::size_t>(
      std::lround(0.5 * ClosedFormOptions{}.stationary.window_s / r.imu.median_dt_s));
  ExpectSameBits(r.stationary.accel_std_mps2, signal::MovingStdDev(r.imu.accel_x_mps2, half));
  ExpectSameBits(r.stationary.gyro_std_radps, signal::MovingStdDev(r.imu.gyro_norm_radps, half));
  EXPECT_FALSE(r.stationary.windows.empty());
}

TEST(FusedPasses, MovingStdDevAgainstDirectWindows) {
  // RunningMoments over a sliding window against the standard deviation of each window computed
  // directly (with a NaN that must be left out, and windows clipped at the ends).
  std::vector<double> x;
  for (int k = 0; k < 200; ++k) x.push_back(3.0 + std::sin(0.37 * k) + 0.01 * k);
  x[57] = std::nan("");
  const std::size_t half = 4;
  const std::vector<double> moving = signal::MovingStdDev(x, half);
  for (std::size_t k = 0; k < x.size(); ++k) {
    double sum = 0.0, sum2 = 0.0;
    int count = 0;
    for (std::size_t i = k > half ? k - half : 0; i < std::min(x.size(), k + half + 1); ++i) {
      if (!std::isfinite(x[i])) continue;
      sum += x[i];
      ++count;
    }
    const double mean = sum / count;
    for (std::size_t i = k > half ? k - half : 0; i < std::min(x.size(), k + half + 1); ++i) {
      if (std::isfinite(x[i])) sum2 += (x[i] - mean) * (x[i] - mean);
    }
    EXPECT_NEAR(moving[k], std::sqrt(sum2 / count), 1e-12) << k;
  }
}

TEST(FusedPasses, ForwardVelocityEqualsSeparatePasses) {
  const ClosedFormResult& r = CityRun().result;
  const ForwardVelocityResult& v = r.forward_velocity;
  // The raw speed is the trapezoid integral of the aligned acceleration.
  ExpectSameBits(v.speed_raw_mps,
                 signal::CumulativeTrapezoid(r.imu.t_s, v.accel_aligned_mps2, 0.0));
  // Clamping as the samples become final equals clamping the unclamped estimate afterwards.
  ForwardVelocityOptions no_clamp;
  no_clamp.clamp_negative = false;
  std::vector<double> unclamped = ForwardVelocity(r.imu, r.stationary, no_clamp).speed_mps;
  bool any_negative = false;
  for (double& speed : unclamped) {
    any_negative = any_negative || speed < 0.0;
    speed = std::max(0.0, speed);
  }
  EXPECT_TRUE(any_negative) << "the test drive must have negative speed to clamp";
  ExpectSameBits(v.speed_mps, unclamped);
}

TEST(FusedPasses, LateralAndLeverArmEqualSeparatePasses) {
  const ClosedFormResult& r = CityRun().result;
  ExpectSameBits(r.lateral.omega_dot_radps2, signal::Gradient(r.imu.t_s, r.imu.gyro_z_radps));
  EXPECT_EQ(r.lever_arm.median_m, signal::Median(r.lever_arm.x_c_samples_m));
  EXPECT_GT(r.lever_arm.count, 100u);
}

TEST(FusedPasses, OnboardYawIsTheUnwrappedInput) {
  const ClosedFormResult& r = CityRun().result;
  ExpectSameBits(r.onboard_yaw_rad, signal::Unwrap(r.imu.onboard_yaw_enu_rad));
}

TEST(FusedPasses, ReusedResultEqualsFreshResult) {
  // A result reused across runs (buffers kept, scratch buffers reordered) gives the same series.
  const DriveRun& run = CityRun();
  ClosedFormResult reused = run.result;
  ClosedFormPipeline(ClosedFormOptions{}).Run(&run.circles.drive, run.drive.drive, &reused);
  ExpectSameBits(reused.dead_reckoning.east_aligned_m, run.result.dead_reckoning.east_aligned_m);
  ExpectSameBits(reused.forward_velocity.speed_mps, run.result.forward_velocity.speed_mps);
  EXPECT_EQ(reused.lever_arm.median_m, run.result.lever_arm.median_m);
  EXPECT_EQ(reused.imu.median_dt_s, run.result.imu.median_dt_s);
}

}  // namespace
}  // namespace nav::closed_form
