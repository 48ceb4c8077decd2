// Benchmarks of the Ceres problems in nav::solvers on synthetic data of known size.
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "nav/core/time.h"
#include "nav/geo/geodesy.h"
#include "nav/metrics/metrics.h"
#include "nav/pipeline/comparison.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/gps_error_model.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/lever_arm.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/solver_settings.h"
#include "nav/solvers/yaw_smoother.h"
#include "solver_counters.h"

namespace {

// The allocator policy `nav` sets at its start (tools/nav/main.cc), for every benchmark of this
// executable (set before main, so before any benchmark allocates).
[[maybe_unused]] const bool kHeapPolicy = (nav::solvers::KeepLargeBuffersInTheHeap(), true);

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
  int iterations = 0;
  for (auto _ : state) {
    const auto result = nav::solvers::FitMagEllipsoid(samples, options);
    iterations = static_cast<int>(result.summary.iterations.size());
    benchmark::DoNotOptimize(result);
  }
  state.counters["ceres_iterations"] = iterations;
}
BENCHMARK(BM_MagEllipsoidSym)->Arg(10000)->Unit(benchmark::kMillisecond);

// A stop-and-go drive of `minutes` at 40 Hz (75 s cycles, as in the tests) with GPS speed.
nav::solvers::AccelBiasInput StopAndGo(int minutes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  nav::solvers::AccelBiasInput input;
  double v = 0.0;
  for (int k = 0; k < minutes * 2400; ++k) {
    const double t = 0.025 * k, phase = std::fmod(t, 75.0);
    const bool stopped = phase < 15.0 || phase >= 69.0;
    const double a = phase >= 15.0 && phase < 23.0   ? 1.5
                     : phase >= 63.0 && phase < 69.0 ? -2.0
                                                     : 0.0;
    input.time_s.push_back(t);
    input.forward_accel_mps2.push_back(a + 0.1 + noise(rng));
    input.stationary.push_back(stopped);
    if (k % 40 == 0) input.gps_speed.push_back({t, v + noise(rng)});
    v = std::max(0.0, v + a * 0.025);
  }
  return input;
}

void BM_SpeedAndBiasStops(benchmark::State& state) {
  const auto input = StopAndGo(static_cast<int>(state.range(0)));
  nav::solvers::AccelBiasOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::EstimateSpeedAndBias(input, options));
  }
}
BENCHMARK(BM_SpeedAndBiasStops)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);

void BM_LeverArm(benchmark::State& state) {
  std::vector<nav::solvers::LeverArmSample> samples;
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.03);
  for (int k = 0; k < state.range(0) * 2400; ++k) {
    const double t = 0.025 * k;
    const double w = 0.25 * std::sin(0.3 * t), wdot = 0.075 * std::cos(0.3 * t);
    samples.push_back({w, wdot, 11.0, w * 11.0 + wdot * 0.35 + 0.08 + noise(rng), 0.0});
  }
  nav::solvers::LeverArmOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::EstimateLeverArm(samples, options));
  }
}
BENCHMARK(BM_LeverArm)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_YawSmoother(benchmark::State& state) {
  std::mt19937 rng(9);
  std::normal_distribution<double> gyro_noise(0.0, 0.005), mag_noise(0.0, 0.035);
  nav::solvers::YawSmootherInput input;
  double yaw = 0.0;
  for (int k = 0; k < state.range(0) * 2400; ++k) {
    const double t = 0.025 * k, rate = 0.5 * std::sin(0.07 * t);
    input.time_s.push_back(t);
    input.gyro_z_radps.push_back(rate + 0.02 + gyro_noise(rng));
    input.mag_yaw_enu_rad.push_back(std::remainder(yaw + mag_noise(rng), 2.0 * M_PI));
    yaw += rate * 0.025;
  }
  nav::solvers::YawSmootherOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(nav::solvers::SmoothYaw(input, options));
  }
}
BENCHMARK(BM_YawSmoother)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);

// The route of the joint-smoother test, lapped to last at least `minutes`.
std::string CityRoute(int minutes) {
  return "yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\nstraight 300\nstop 10\n"
         "turn right 20 90\nstraight 200\nroundabout 12 90\nstraight 300\nuturn left 10\n"
         "straight 400\nstop 5\nlaps " +
         std::to_string(minutes / 3 + 1) + "\n";
}

// A simulated city drive of `minutes` (laps of the route of the joint-smoother test) as smoother
// input; the magnetometer calibrated by the closed-form circle fit of the drive itself. The
// simulator's default GPS (Gauss-Markov bias), or with white_gps a white one (no bias, outliers).
nav::solvers::JointSmootherInput CityDrive(int minutes, bool white_gps = false) {
  nav::sim::SimulationConfig config;
  config.seed = 5;
  if (white_gps) config.gps.bias_sigma_m = config.gps.outlier_probability = 0.0;
  config.raw_sentences = false;
  config.duration_s = 60.0 * minutes;
  const std::string route = CityRoute(minutes);
  const auto sim = nav::sim::Simulate(config, nav::sim::ParseRouteText(route, "city", 13.0));
  const auto& imu = sim.drive.imu.samples;
  std::vector<Eigen::Vector2d> xy;
  for (const auto& s : imu) xy.push_back(s.mag_tesla.head<2>());
  const auto calibration = nav::solvers::InitialCircleFit(xy);
  nav::solvers::JointSmootherInput input;
  const double t0 = nav::NanosToSeconds(imu.front().time_ns);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    input.time_s.push_back(nav::NanosToSeconds(imu[k].time_ns) - t0);
    input.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    input.forward_accel_mps2.push_back(imu[k].accel_mps2.x());
    input.lateral_accel_mps2.push_back(imu[k].accel_mps2.y());
    input.gyro_x_radps.push_back(imu[k].gyro_radps.x());
    input.gyro_y_radps.push_back(imu[k].gyro_radps.y());
    input.mag_yaw_enu_rad.push_back(nav::solvers::CalibratedYawEnu(calibration, xy[k]));
    input.stationary.push_back(std::abs(sim.truth.samples[k].speed_mps) < 1e-3);
  }
  const auto& c = sim.truth.constants;
  const nav::LocalEnu enu(c.origin_latitude_deg, c.origin_longitude_deg, c.origin_altitude_m);
  for (const auto& fix : sim.drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    input.gps.push_back({nav::NanosToSeconds(fix.time_ns) - t0, p.head<2>(), fix.hdop});
  }
  return input;
}

// The solve alone (BM_JointSmoother) and with the covariances of the globals and of the position
// every 5 s (BM_JointSmootherCovariance, what `nav run` / `nav optimise` do).
void JointSmootherBench(benchmark::State& state, bool covariance) {
  const auto input = CityDrive(static_cast<int>(state.range(0)));
  nav::solvers::JointSmootherOptions options;
  options.heading_offset_initial_rad = 14.0 * M_PI / 180.0;
  options.gps_latency_s = 0.1;
  options.compute_covariance = covariance;
  ceres::Solver::Summary summary;
  for (auto _ : state) {
    const auto result = nav::solvers::SmoothDrive(input, options);
    summary = result.summary;
    benchmark::DoNotOptimize(result);
  }
  state.counters["imu_samples"] = static_cast<double>(input.time_s.size());
  nav::bench::SolverCounters(state, summary);
}
void BM_JointSmoother(benchmark::State& state) { JointSmootherBench(state, false); }
void BM_JointSmootherCovariance(benchmark::State& state) { JointSmootherBench(state, true); }
BENCHMARK(BM_JointSmootherCovariance)
    ->Arg(10)
    ->Arg(60)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_JointSmoother)
    ->Arg(10)
    ->Arg(60)
    ->Arg(240)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The joint smoother with covariances, then the automatic GPS error model (ApplyGpsErrorModel,
// auto) on args (GPS, minutes) of the city drive with the default GPS (GPS 0: correlated, two
// more solves) or a white one (GPS 1: detected white, no further solve): its cost against the
// white solve alone (counter auto_over_white).
void BM_GpsErrorModelAuto(benchmark::State& state) {
  const auto input = CityDrive(static_cast<int>(state.range(1)), state.range(0) == 1);
  nav::solvers::JointSmootherOptions options;
  options.heading_offset_initial_rad = 14.0 * M_PI / 180.0;
  options.gps_latency_s = 0.1;
  nav::solvers::GpsErrorModelSettings settings;
  settings.model = nav::solvers::GpsErrorModel::kAuto;
  nav::solvers::GpsErrorModelEstimate estimate;
  using Clock = std::chrono::steady_clock;
  double white_s = 0.0, model_s = 0.0;  // wall time of the white solve and of the model
  for (auto _ : state) {
    nav::solvers::JointSmootherOptions solved = options;
    const auto start = Clock::now();
    nav::solvers::JointSmootherResult joint = nav::solvers::SmoothDrive(input, solved);
    const auto white = Clock::now();
    estimate = nav::solvers::ApplyGpsErrorModel(settings, input, &solved, &joint);
    white_s += std::chrono::duration<double>(white - start).count();
    model_s += std::chrono::duration<double>(Clock::now() - white).count();
    benchmark::DoNotOptimize(joint);
  }
  state.counters["gauss_markov"] = estimate.chosen == "gauss-markov" ? 1.0 : 0.0;
  state.counters["white_solve_s"] = white_s;
  // (white solve + model) / white solve: the budget is 3 (correlated) and 1.3 (white).
  state.counters["auto_over_white"] = (white_s + model_s) / white_s;
}
BENCHMARK(BM_GpsErrorModelAuto)
    ->Args({0, 10})
    ->Args({1, 10})
    ->Args({0, 60})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Donuts and the city drive of CityDrive (`minutes`) as nav optimise reads them, and the chain
// of nav optimise on them (RunOptimisePipeline, default settings: magnetometer fit, speed, lever
// arm, yaw, joint smoother with the automatic GPS error model, covariances).
struct OptimisedDrive {
  nav::Drive donuts, drive;
};
OptimisedDrive DonutsAndCity(int minutes) {
  nav::sim::SimulationConfig config;
  config.seed = 5;
  OptimisedDrive out;
  out.donuts = nav::sim::Simulate(config, nav::sim::DonutsRoute(5, 7.0, 2.5)).drive;
  config.seed = 6;
  config.duration_s = 60.0 * minutes;
  const std::string route = CityRoute(minutes);
  out.drive = nav::sim::Simulate(config, nav::sim::ParseRouteText(route, "city", 13.0)).drive;
  return out;
}

// The whole Ceres chain of nav optimise; counters: each stage's wall time of the last run [s].
void BM_OptimiseChain(benchmark::State& state) {
  const OptimisedDrive d = DonutsAndCity(static_cast<int>(state.range(0)));
  nav::pipeline::OptimiseSettings settings;
  settings.solver.function_tolerance = 1e-6;  // nav optimise's default
  nav::pipeline::OptimiseResult result;
  for (auto _ : state) {
    result = nav::pipeline::RunOptimisePipeline(d.donuts, d.drive, settings);
    benchmark::DoNotOptimize(result);
  }
  for (const auto& t : result.stage_timings) state.counters[t.stage] = t.seconds;
}
BENCHMARK(BM_OptimiseChain)->Arg(15)->Arg(60)->Unit(benchmark::kMillisecond)->Iterations(1);

// The GPS-outage metric's re-solves (JointOutageEstimator, outages of 30, 60 and 120 s every
// 30 s) after the chain on args (minutes, reduced): reduced 1 the reduced problems (window
// +- kOutageFreeMarginS free), 0 the whole problem free in each.
void BM_OutageReSolves(benchmark::State& state) {
  const OptimisedDrive d = DonutsAndCity(static_cast<int>(state.range(0)));
  nav::pipeline::OptimiseSettings settings;
  settings.solver.function_tolerance = 1e-6;
  const auto optimised = nav::pipeline::RunOptimisePipeline(d.donuts, d.drive, settings);
  std::vector<double> t, east, north;
  for (const auto& fix : optimised.gps) {
    t.push_back(fix.time_s);
    east.push_back(fix.enu_m.x());
    north.push_back(fix.enu_m.y());
  }
  const nav::metrics::OutageOptions options;
  const double margin_s = state.range(1) == 1 ? nav::pipeline::kOutageFreeMarginS
                                              : std::numeric_limits<double>::infinity();
  std::vector<nav::metrics::OutageDurationMetrics> errors;
  nav::pipeline::OutageSolveLog log;
  for (auto _ : state) {
    log.solves = 0;
    errors = nav::metrics::OutageErrors(
        t, east, north,
        nav::pipeline::JointOutageEstimator(optimised, options, t.front(), &log, margin_s),
        options);
    benchmark::DoNotOptimize(errors);
  }
  state.counters["solves"] = static_cast<double>(log.solves);
  for (const auto& e : errors) {
    state.counters["mean_" + std::to_string(static_cast<int>(e.duration_s)) + "s_m"] =
        e.mean_error_m;
  }
}
BENCHMARK(BM_OutageReSolves)
    ->Args({15, 0})
    ->Args({15, 1})
    ->Args({60, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
