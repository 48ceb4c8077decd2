// Benchmarks of the Ceres problems in nav::solvers on synthetic data of known size.
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "nav/solvers/mag_calibration.h"

namespace {

// n samples of circles (30 s per turn at 40 Hz, rolled by tilt_rad sin(0.05 k)) with a skewed
// soft iron, hard iron and magnetometer noise: raw = D b + c + noise.
std::vector<Eigen::Vector3d> MagCircles(int n, double tilt_rad) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 9e-8);
  Eigen::Matrix3d distortion;
  distortion << 1.10, 0.06, -0.03, 0.06, 0.92, 0.04, -0.03, 0.04, 1.02;
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 9e-6);
  std::vector<Eigen::Vector3d> samples;
  for (int k = 0; k < n; ++k) {
    const double yaw = 2.0 * M_PI * k / 1200.0;
    const double roll = tilt_rad * std::sin(0.05 * k);
    // Field in the vehicle frame: Rx(roll)^T Rz(yaw)^T (0, B_h, B_v).
    const double bx = 21.15e-6 * std::sin(yaw), by = 21.15e-6 * std::cos(yaw), bz = -47.5e-6;
    const Eigen::Vector3d b(bx, std::cos(roll) * by + std::sin(roll) * bz,
                            -std::sin(roll) * by + std::cos(roll) * bz);
    Eigen::Vector3d raw = distortion * b + hard_iron;
    for (int i = 0; i < 3; ++i) raw(i) += noise(rng);
    samples.push_back(raw);
  }
  return samples;
}

void BM_MagEllipseSym(benchmark::State& state) {
  const auto samples3 = MagCircles(static_cast<int>(state.range(0)), 0.0);
  std::vector<Eigen::Vector2d> samples;
  for (const auto& m : samples3) samples.push_back(m.head<2>());
  nav::solvers::MagCalibrationOptions options;
  options.fit_type = nav::solvers::MagFitType::kSym;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::FitMagEllipse(samples, options));
  }
}
BENCHMARK(BM_MagEllipseSym)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_MagEllipseAuto(benchmark::State& state) {
  const auto samples3 = MagCircles(static_cast<int>(state.range(0)), 0.0);
  std::vector<Eigen::Vector2d> samples;
  for (const auto& m : samples3) samples.push_back(m.head<2>());
  nav::solvers::MagCalibrationOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::FitMagEllipse(samples, options));
  }
}
BENCHMARK(BM_MagEllipseAuto)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_MagEllipsoidSym(benchmark::State& state) {
  const auto samples = MagCircles(static_cast<int>(state.range(0)), 0.6);
  nav::solvers::MagCalibrationOptions options;
  options.fit_type = nav::solvers::MagFitType::kSym;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::FitMagEllipsoid(samples, options));
  }
}
BENCHMARK(BM_MagEllipsoidSym)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
