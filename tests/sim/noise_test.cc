// Statistics of the simulated sensor errors on long static runs: white-noise density (sample
// variance and Allan deviation), bias random walk, determinism and stream independence.
#include <cmath>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/units.h"
#include "nav/sim/simulator.h"
#include "sim_test_support.h"

namespace nav::sim {
namespace {

// A parked car for `duration_s` (the route is a 1 m creep at the very end, cut off).
SimulationConfig StaticConfig(double duration_s) {
  SimulationConfig config;
  config.duration_s = duration_s;
  config.lead_in_s = duration_s + 10.0;
  config.imu.vibration_accel_amplitude_mps2 = 0.0;
  config.imu.vibration_accel_noise_mps2 = 0.0;
  config.imu.vibration_gyro_amplitude_radps = 0.0;
  config.imu.accel_bias_walk = 0.0;
  config.imu.gyro_bias_walk = 0.0;
  config.imu.bias_step_rate_per_hour = 0.0;
  return config;
}

Route Creep() { return ParseRouteText("straight 1\n", "creep", 1.0); }

double Variance(const std::vector<double>& x) {
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / x.size();
  double sum = 0.0;
  for (double v : x) sum += (v - mean) * (v - mean);
  return sum / (x.size() - 1);
}

// Non-overlapping Allan variance at cluster size m: 1/(2(K-1)) sum (mean_{k+1} - mean_k)^2.
double AllanVariance(const std::vector<double>& x, std::size_t m) {
  std::vector<double> means;
  for (std::size_t i = 0; i + m <= x.size(); i += m) {
    means.push_back(std::accumulate(x.begin() + i, x.begin() + i + m, 0.0) / m);
  }
  double sum = 0.0;
  for (std::size_t k = 0; k + 1 < means.size(); ++k) {
    sum += (means[k + 1] - means[k]) * (means[k + 1] - means[k]);
  }
  return sum / (2.0 * (means.size() - 1));
}

TEST(SimulatorNoise, WhiteNoiseHasTheConfiguredDensity) {
  // GIVEN one hour parked at 40 Hz with only white noise (plus constant biases)
  const SimulationConfig config = StaticConfig(3600.0);
  const SimulatedDrive sim = Simulate(config, Creep());
  const double rate = config.imu.rate_hz;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> accel, gyro;
    for (const ImuSample& s : sim.drive.imu.samples) {
      accel.push_back(s.accel_mps2[axis]);
      gyro.push_back(s.gyro_radps[axis]);
    }
    // THEN sigma^2 = density^2 * rate, and the Allan variance at tau = 1 s is density^2 / tau.
    const double accel_density = config.imu.accel_noise_density;
    const double gyro_density = config.imu.gyro_noise_density;
    EXPECT_NEAR(std::sqrt(Variance(accel)) / (accel_density * std::sqrt(rate)), 1.0, 0.1) << axis;
    EXPECT_NEAR(std::sqrt(Variance(gyro)) / (gyro_density * std::sqrt(rate)), 1.0, 0.1) << axis;
    const std::size_t m = static_cast<std::size_t>(rate);  // tau = 1 s
    EXPECT_NEAR(std::sqrt(AllanVariance(accel, m)) / accel_density, 1.0, 0.1) << axis;
    EXPECT_NEAR(std::sqrt(AllanVariance(gyro, m)) / gyro_density, 1.0, 0.1) << axis;
  }
  // The magnetometer: sigma = density * sqrt(rate) around the constant distorted field.
  std::vector<double> mag;
  for (const ImuSample& s : sim.drive.imu.samples) mag.push_back(s.mag_tesla.x());
  SimulationConfig quiet = config;
  quiet.mag.disturbance_rate_per_min = 0.0;
  const SimulatedDrive calm = Simulate(quiet, Creep());
  std::vector<double> calm_mag;
  for (const ImuSample& s : calm.drive.imu.samples) calm_mag.push_back(s.mag_tesla.x());
  EXPECT_NEAR(std::sqrt(Variance(calm_mag)) / (config.mag.noise_density_tesla * std::sqrt(rate)),
              1.0, 0.1);
  EXPECT_GT(Variance(mag), 1.5 * Variance(calm_mag)) << "disturbance bursts add variance";
}

TEST(SimulatorNoise, BiasesFollowTheConfiguredRandomWalk) {
  // GIVEN one hour parked, no white noise, random-walk biases
  SimulationConfig config = StaticConfig(3600.0);
  config.imu.accel_noise_density = 0.0;
  config.imu.gyro_noise_density = 0.0;
  config.imu.accel_bias_walk = 3e-5;
  config.imu.gyro_bias_walk = 4e-6;
  SimulationConfig ideal = config;
  ideal.imu_errors = false;
  const SimulatedDrive sim = Simulate(config, Creep());
  const SimulatedDrive truth = Simulate(ideal, Creep());
  const double dt = 1.0 / config.imu.rate_hz;
  const Eigen::Vector3d accel_scale = sim.truth.constants.accel_scale;
  const Eigen::Vector3d gyro_scale = sim.truth.constants.gyro_scale;
  for (int axis = 0; axis < 3; ++axis) {
    // The bias in the measurements: y - (1 + s) y_true; its increments have variance q^2 dt.
    std::vector<double> accel_steps, gyro_steps;
    double previous_a = 0.0, previous_g = 0.0;
    for (std::size_t k = 0; k < sim.drive.imu.size(); ++k) {
      const double a = sim.drive.imu.samples[k].accel_mps2[axis] -
                       (1.0 + accel_scale[axis]) * truth.drive.imu.samples[k].accel_mps2[axis];
      const double g = sim.drive.imu.samples[k].gyro_radps[axis] -
                       (1.0 + gyro_scale[axis]) * truth.drive.imu.samples[k].gyro_radps[axis];
      EXPECT_NEAR(a, sim.truth.samples[k].accel_bias_mps2[axis], 1e-12);
      if (k > 0) {
        accel_steps.push_back(a - previous_a);
        gyro_steps.push_back(g - previous_g);
      }
      previous_a = a;
      previous_g = g;
    }
    EXPECT_NEAR(std::sqrt(Variance(accel_steps) / dt) / config.imu.accel_bias_walk, 1.0, 0.1);
    EXPECT_NEAR(std::sqrt(Variance(gyro_steps) / dt) / config.imu.gyro_bias_walk, 1.0, 0.1);
  }
}

TEST(SimulatorNoise, BiasStepsHappenAtTheConfiguredRate) {
  SimulationConfig config = StaticConfig(4.0 * 3600.0);
  config.imu.rate_hz = 10.0;
  config.imu.bias_step_rate_per_hour = 20.0;
  const SimulatedDrive sim = Simulate(config, Creep());
  int steps = 0;
  for (std::size_t k = 1; k < sim.truth.samples.size(); ++k) {
    if (sim.truth.samples[k].gyro_bias_radps != sim.truth.samples[k - 1].gyro_bias_radps) ++steps;
  }
  // 80 expected; Poisson sigma ~9.
  EXPECT_GT(steps, 50);
  EXPECT_LT(steps, 110);
}

TEST(SimulatorNoise, SameSeedSameBitsDifferentSeedDifferentNumbers) {
  SimulationConfig config;
  config.duration_s = 120.0;
  const Route route = testing::MixedRoute();
  const SimulatedDrive a = Simulate(config, route);
  const SimulatedDrive b = Simulate(config, route);
  config.seed = 2;
  const SimulatedDrive c = Simulate(config, route);
  ASSERT_EQ(a.drive.imu.size(), b.drive.imu.size());
  bool all_equal = true;
  for (std::size_t k = 0; k < a.drive.imu.size(); ++k) {
    all_equal =
        all_equal && a.drive.imu.samples[k].accel_mps2 == b.drive.imu.samples[k].accel_mps2 &&
        a.drive.imu.samples[k].gyro_radps == b.drive.imu.samples[k].gyro_radps &&
        a.drive.imu.samples[k].mag_tesla == b.drive.imu.samples[k].mag_tesla &&
        a.drive.imu.samples[k].onboard.yaw_enu_rad == b.drive.imu.samples[k].onboard.yaw_enu_rad;
  }
  EXPECT_TRUE(all_equal);
  ASSERT_EQ(a.drive.gps.size(), b.drive.gps.size());
  for (std::size_t k = 0; k < a.drive.gps.size(); ++k) {
    EXPECT_EQ(a.drive.gps.fixes[k].latitude_deg, b.drive.gps.fixes[k].latitude_deg);
    EXPECT_EQ(a.drive.gps.fixes[k].time_ns, b.drive.gps.fixes[k].time_ns);
  }
  int differing = 0;
  for (std::size_t k = 0; k < a.drive.imu.size(); ++k) {
    if (a.drive.imu.samples[k].accel_mps2 != c.drive.imu.samples[k].accel_mps2) ++differing;
  }
  EXPECT_EQ(differing, static_cast<int>(a.drive.imu.size()));
  // The trajectory itself does not depend on the seed.
  EXPECT_EQ(a.truth.samples.back().position_enu_m, c.truth.samples.back().position_enu_m);
}

TEST(SimulatorNoise, ChangingOneSensorLeavesTheOthersAlone) {
  SimulationConfig config;
  config.duration_s = 60.0;
  const Route route = testing::MixedRoute();
  const SimulatedDrive a = Simulate(config, route);
  config.imu.gyro_noise_density *= 3.0;
  config.gps.white_sigma_m *= 2.0;
  config.mag.disturbance_rate_per_min = 5.0;
  const SimulatedDrive b = Simulate(config, route);
  for (std::size_t k = 0; k < a.drive.imu.size(); ++k) {
    ASSERT_EQ(a.drive.imu.samples[k].accel_mps2, b.drive.imu.samples[k].accel_mps2) << k;
    ASSERT_NE(a.drive.imu.samples[k].gyro_radps, b.drive.imu.samples[k].gyro_radps) << k;
  }
  for (std::size_t k = 0; k < a.drive.gps.size(); ++k) {
    EXPECT_EQ(a.drive.gps.fixes[k].hdop, b.drive.gps.fixes[k].hdop);
  }
}

TEST(SimulatorNoise, GpsErrorsHaveTheConfiguredSize) {
  SimulationConfig config;
  config.duration_s = 4.0 * 3600.0;
  config.lead_in_s = config.duration_s + 1.0;
  config.imu.rate_hz = 1.0;
  config.gps.hdop_wander = 0.0;
  config.gps.outlier_probability = 0.0;
  config.gps.dropout_probability = 0.05;
  config.gps.outages = {{1000.0, 100.0}};
  const SimulatedDrive sim = Simulate(config, Creep());
  // Dropouts and the outage remove fixes.
  const double expected = (config.duration_s - 0.4 - 100.0) * 0.95;
  EXPECT_NEAR(static_cast<double>(sim.drive.gps.size()), expected, 0.02 * expected);
  std::vector<double> east;
  for (const GpsTruth& g : sim.truth.gps) {
    east.push_back(g.error_enu_m.x());
    EXPECT_FALSE(NanosToSeconds(g.time_ns - sim.drive.imu.samples.front().time_ns) >= 1000.0 &&
                 NanosToSeconds(g.time_ns - sim.drive.imu.samples.front().time_ns) < 1100.0);
  }
  // Total variance: bias^2 + (HDOP sigma_w)^2.
  const double sigma =
      std::hypot(config.gps.bias_sigma_m, config.gps.hdop * config.gps.white_sigma_m);
  EXPECT_NEAR(std::sqrt(Variance(east)) / sigma, 1.0, 0.2);
  ASSERT_EQ(sim.drive.metadata.gps.gaps.size(), 1u);
}

}  // namespace
}  // namespace nav::sim
