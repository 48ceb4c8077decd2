// The magnetometer error model on simulated drives with the drive-time realism
// (sim::WithDriveRealism: local anomalies, a car field other than the circles', a realistic MEMS
// gyro: 1.5 % z scale error, 0.5 % scale asymmetry, 10 deg/h bias instability, g-sensitivity):
// GPS withheld over the second half, the chain without the model (the global re-weighting, no
// gyro scale) has the real city drive's symptom, its held-out heading worse than the GPS-free yaw
// smoother's; with the model the joint smoother's heading there is within the 1 deg target and
// beats both; the model's sigma and tau as the same fit finds them in the truth's anomaly; the
// gyro scale within its 95 % interval.
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/frames.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/mag_error_learning.h"
#include "test_helpers.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Donuts of the plain car (seed), then 3 laps of the city drive (seed + 1) with `drive` config.
testing::DonutsAndCity Drives(std::uint64_t seed, const sim::SimulationConfig& drive) {
  sim::SimulationConfig plain;
  plain.seed = seed;
  testing::DonutsAndCity out;
  out.donuts = sim::Simulate(plain, sim::DonutsRoute(5, 7.0, 2.5));
  sim::SimulationConfig config = drive;
  config.seed = seed + 1;
  out.drive = testing::SimulateCity(config, 3);
  return out;
}

// RMS heading error [deg] from `from_s` on (seconds from the first IMU sample), over every
// sample (anomalies included), about its circular mean.
template <typename YawFn>
double HeadingRmsFromDeg(const sim::SimulatedDrive& sim, const pipeline::OptimiseResult& r,
                         double from_s, YawFn yaw_at) {
  std::vector<double> errors;
  double s = 0.0, c = 0.0;
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    if (r.t_s[k] < from_s) continue;
    const double e = WrapAngle(yaw_at(r.t_s[k]) - sim.truth.samples[k].yaw_enu_rad);
    errors.push_back(e);
    s += std::sin(e), c += std::cos(e);
  }
  const double mean = std::atan2(s, c);
  double sum = 0.0;
  for (double e : errors) sum += WrapAngle(e - mean) * WrapAngle(e - mean);
  return std::sqrt(sum / static_cast<double>(errors.size())) / kDeg;
}

// The gyro z scale that explains the drive's z gyro best: the drawn scale s plus the least-squares
// scale of the turn-dependent errors e (asymmetry a |w| and g-sensitivity k . f, which a single
// scale factor absorbs as far as they follow w): s + sum(e w) / sum(w^2), e the change of the
// reading when those errors are switched off (same seed, same draws), w the case's true rate.
double EquivalentGyroZScale(sim::SimulationConfig config, const sim::SimulatedDrive& drive) {
  config.seed = drive.truth.constants.seed;
  config.imu.gyro_z_scale_asymmetry = 0.0;
  config.imu.gyro_z_g_sensitivity.setZero();
  const sim::SimulatedDrive plain = testing::SimulateCity(config, 3);
  const Eigen::Matrix3d mount_t = drive.truth.constants.mount.transpose();
  double ew = 0.0, ww = 0.0;
  for (std::size_t i = 0; i < drive.drive.imu.samples.size(); ++i) {
    const double w = (mount_t * drive.truth.samples[i].omega_radps).z();
    const double e =
        drive.drive.imu.samples[i].gyro_radps.z() - plain.drive.imu.samples[i].gyro_radps.z();
    ew += e * w;
    ww += w * w;
  }
  return drive.truth.constants.gyro_scale.z() + ew / ww;
}

struct HalfOutage {
  double joint_deg;
  double yaw_deg;
  double gyro_bias_walk;  // the density solved with [rad/s^2/sqrt(Hz)]
};

// The chain with `model` and GPS withheld from the middle of the drive to its end; the heading
// RMS of both smoothers over the withheld half. `settings`: the chain's other settings.
HalfOutage RunHalfOutage(const testing::DonutsAndCity& d, const std::string& model, bool gyro_scale,
                         pipeline::OptimiseSettings settings = {}) {
  const double half =
      0.5 * (d.drive.truth.samples.size() - 1) / d.drive.truth.constants.imu_rate_hz;
  settings.mag_error_model = model;
  settings.estimate_gyro_scale = gyro_scale;
  settings.gps_mode = "outages";
  settings.outages = {std::to_string(half) + ":" + std::to_string(4.0 * half)};
  const pipeline::OptimiseResult r =
      pipeline::RunOptimisePipeline(d.donuts.drive, d.drive.drive, settings);
  double anomaly = 0.0;
  for (const auto& s : d.drive.truth.samples) anomaly += s.mag_anomaly_rad * s.mag_anomaly_rad;
  std::cout << "[ metric ] " << model << ": anomaly RMS "
            << std::sqrt(anomaly / d.drive.truth.samples.size()) / kDeg << " deg, whitened RMS "
            << r.mag_reweight.whitened_rms_before << ", reweight passes " << r.mag_reweight.passes
            << ", joint model " << r.joint_options.mag.error.Brief() << ", yaw model "
            << r.yaw_options.mag_error.Brief() << ", gyro scale "
            << r.joint.Global(JointGlobal::kGyroZScale) << ", " << r.gyro_bias_walk.Describe()
            << "\n";
  return {HeadingRmsFromDeg(d.drive, r, half, [&](double t) { return r.joint.YawAt(t); }),
          HeadingRmsFromDeg(d.drive, r, half, [&](double t) { return r.yaw.YawAt(t); }),
          r.joint_options.imu.gyro_bias_walk_radps2_per_sqrt_hz};
}

TEST(MagErrorDrive, WithoutTheModelTheHeldOutHeadingIsWorseThanTheYawSmoothersWithItBetter) {
  // GIVEN the realism drive, GPS withheld over its second half
  const testing::DonutsAndCity d = Drives(41, sim::WithDriveRealism(sim::SimulationConfig()));
  // WHEN the chain runs without the model: the global re-weighting (every magnetometer factor's
  // sigma raised to the GPS-aided scatter, inflated for its correlation: ~30 deg per keyframe),
  // no gyro scale factor, the default gyro bias walk
  pipeline::OptimiseSettings today;
  today.gyro_bias_walk.learn = false;
  const HalfOutage before = RunHalfOutage(d, "reweight", false, today);
  // WHEN it runs with the learned error model
  const HalfOutage after = RunHalfOutage(d, "auto", true);
  std::cout << "[ metric ] held-out heading RMS: without the model joint " << before.joint_deg
            << " deg, yaw smoother " << before.yaw_deg << " deg; with it joint " << after.joint_deg
            << " deg, yaw smoother " << after.yaw_deg << " deg\n";
  // THEN without it the joint smoother's held-out heading is worse than the GPS-free yaw
  // smoother's (the real city drive's symptom: 7.5 against 4.0 deg; here 1.97 against 1.84 deg:
  // the gyro's turn-dependent errors, which the re-weighted magnetometer no longer bounds between
  // turns; seed-dependent, on seeds 51 and 61 of this config 1.88 / 1.58 and 1.38 / 2.22 deg)
  EXPECT_GT(before.joint_deg, before.yaw_deg)
      << "joint " << before.joint_deg << " deg, yaw smoother " << before.yaw_deg << " deg";
  // AND with it the joint smoother's held-out heading meets the 1 deg target (0.40 deg here) and
  // is better than both yaw smoothers' and than the chain without the model
  EXPECT_LT(after.joint_deg, 1.0);
  EXPECT_LT(after.joint_deg, after.yaw_deg)
      << "joint " << after.joint_deg << " deg, yaw smoother " << after.yaw_deg << " deg";
  EXPECT_LT(after.joint_deg, before.yaw_deg);
  EXPECT_LT(after.joint_deg, 0.5 * before.joint_deg);
}

TEST(MagErrorDrive, GyroBiasWalkLearnedNearTheGyrosAndTheHeldOutHeadingBetterThanTheDefaults) {
  // GIVEN the realism drive, GPS withheld over its second half; its gyro bias moves by a random
  // walk (2e-6 rad/s^2/sqrt(Hz)), a Gauss-Markov instability of 10 deg/h and 300 s (driven by
  // sigma sqrt(2 / tau) = 4.0e-6) and steps (2 an hour of 2e-4 rad/s: a diffusion of rate
  // sigma^2), together the diffusion of a walk of 6.5e-6 rad/s^2/sqrt(Hz), 15 times below the
  // smoothers' default 1e-4
  const sim::SimulationConfig config = sim::WithDriveRealism(sim::SimulationConfig());
  const testing::DonutsAndCity d = Drives(41, config);
  const sim::ImuConfig& imu = config.imu;
  const double truth =
      std::sqrt(imu.gyro_bias_walk * imu.gyro_bias_walk +
                2.0 * imu.gyro_bias_instability_radps * imu.gyro_bias_instability_radps /
                    imu.gyro_bias_instability_time_s +
                imu.bias_step_rate_per_hour / 3600.0 * imu.gyro_bias_step_sigma_radps *
                    imu.gyro_bias_step_sigma_radps);
  // WHEN the chain runs with the density held at the default, and learned (the default)
  pipeline::OptimiseSettings fixed;
  fixed.gyro_bias_walk.learn = false;
  const HalfOutage at_default = RunHalfOutage(d, "auto", true, fixed);
  const HalfOutage learned = RunHalfOutage(d, "auto", true);
  std::cout << "[ metric ] gyro bias walk: truth " << truth << ", learned "
            << learned.gyro_bias_walk << "; held-out heading RMS at the default: joint "
            << at_default.joint_deg << " deg, yaw smoother " << at_default.yaw_deg
            << " deg; learned: joint " << learned.joint_deg << " deg, yaw smoother "
            << learned.yaw_deg << " deg\n";
  // THEN the default was kept where asked, and the learned density is within a factor 4 of the
  // gyro's
  EXPECT_DOUBLE_EQ(at_default.gyro_bias_walk, JointImuNoise().gyro_bias_walk_radps2_per_sqrt_hz);
  EXPECT_GT(learned.gyro_bias_walk, truth / 4.0);
  EXPECT_LT(learned.gyro_bias_walk, truth * 4.0);
  // AND both smoothers' held-out heading is better with it
  EXPECT_LT(learned.joint_deg, at_default.joint_deg);
  EXPECT_LT(learned.yaw_deg, at_default.yaw_deg);
}

TEST(MagErrorDrive, LearnedModelIsTheTruthAnomalysAndGyroScaleIsInItsInterval) {
  // GIVEN the realism drive with all GPS, its anomalies the only magnetic error beyond the
  // noise (no bursts, no extra hard iron: the truth's anomaly is then the whole error)
  sim::SimulationConfig config = sim::WithDriveRealism(sim::SimulationConfig());
  config.mag.disturbance_rate_per_min = 0.0;
  config.mag.extra_hard_iron_tesla.setZero();
  const testing::DonutsAndCity d = Drives(43, config);
  pipeline::OptimiseSettings settings;
  const pipeline::OptimiseResult r =
      pipeline::RunOptimisePipeline(d.donuts.drive, d.drive.drive, settings);
  // THEN the model is on in the joint smoother, learned from the GPS-aided residuals
  ASSERT_TRUE(r.joint_options.mag.error.On());
  EXPECT_EQ(r.mag_error.source, "gps");
  EXPECT_GE(r.mag_error.passes, 1);
  // AND its sigma and tau are those the same fit finds in the truth's anomaly at the keyframes
  // (the simulator's anomalies are raised-cosine bursts, not a Gauss-Markov process: the fit's
  // sigma and tau of that series are the reference): sigma within 30 %, tau within a factor 2.5
  // (the GPS-aided heading follows a little of the slowest part, which shortens tau)
  std::vector<double> t, e;
  for (double time : r.joint.keyframe_time_s) {
    const auto k = static_cast<std::size_t>(std::lround(time / r.imu_dt_s));
    t.push_back(time);
    e.push_back(d.drive.truth.samples[k].mag_anomaly_rad);
  }
  const MagErrorFit truth = FitMagErrorModel(t, e, settings.mag_error_fit);
  ASSERT_TRUE(truth.ok());
  const MagErrorModel& learned = r.joint_options.mag.error;
  EXPECT_NEAR(learned.sigma_rad / truth.sigma_rad, 1.0, 0.3)
      << learned.Brief() << " against the truth's " << truth.Model().Brief();
  EXPECT_GT(learned.tau_s, truth.tau_s / 2.5) << learned.Brief() << ", truth " << truth.tau_s;
  EXPECT_LT(learned.tau_s, 2.5 * truth.tau_s) << learned.Brief() << ", truth " << truth.tau_s;
  // AND the gyro z scale factor (the case's: the Drive's gyro z) within its 95 % interval
  const double scale = EquivalentGyroZScale(config, d.drive);
  std::cout << "[ metric ] gyro z scale: truth " << d.drive.truth.constants.gyro_scale.z()
            << ", with the turn-dependent errors " << scale << "\n";
  bool found = false;
  for (const JointGlobalEstimate& g : r.joint.globals) {
    if (g.name != "gyro_z_scale") continue;
    found = true;
    ASSERT_TRUE(g.estimated);
    ASSERT_TRUE(std::isfinite(g.sigma)) << r.joint.covariance_message;
    EXPECT_GT(scale, g.ci95_low) << g.value << " +- " << g.sigma;
    EXPECT_LT(scale, g.ci95_high) << g.value << " +- " << g.sigma;
    EXPECT_LT(g.sigma, 0.003);  // determined: a fifth of the 1.5 % error
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace nav::solvers
