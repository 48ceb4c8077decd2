// The closed-form pipeline (docs/closed-form.md) on a 1-hour 40 Hz drive, excluding loading:
// a synthetic but realistic city drive (stops every ~minute, left and right turns, biases, noise,
// hard and soft iron) and a 3-minute circles recording, built once outside the timed loop.
#include <benchmark/benchmark.h>

#include "common/synthetic_drive.h"
#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"

namespace {

struct Inputs {
  nav::testing::SyntheticDrive circles, drive;
};

const Inputs& HourDrive() {
  static const Inputs inputs = [] {
    nav::testing::SyntheticOptions o;
    Eigen::Matrix2d r;
    r << std::cos(0.5), -std::sin(0.5), std::sin(0.5), std::cos(0.5);
    o.soft_iron = r * Eigen::Vector2d(1.2, 0.9).asDiagonal() * r.transpose();
    o.hard_iron = Eigen::Vector2d(15e-6, -8e-6);
    o.mag_noise_tesla = 0.1e-6;
    o.accel_noise_mps2 = 0.03;
    o.gyro_noise_radps = 0.002;
    o.gyro_z_bias_radps = 0.0005;
    o.accel_x_bias_mps2 = 0.1;
    o.gps_noise_m = 0.3;
    Inputs in;
    in.circles = nav::testing::MakeCircles(o);
    in.drive = nav::testing::MakeSyntheticDrive(nav::testing::CityDrive(60.0), o);
    return in;
  }();
  return inputs;
}

// The result is reused across runs, as a caller running many drives or a parameter sweep does:
// every series is written into its existing buffer (no allocation after the first run).
void BM_ClosedFormPipelineHour40Hz(benchmark::State& state) {
  const Inputs& in = HourDrive();
  const nav::closed_form::ClosedFormPipeline pipeline{nav::closed_form::ClosedFormOptions{}};
  nav::closed_form::ClosedFormResult result;
  for (auto _ : state) {
    pipeline.Run(&in.circles.drive, in.drive.drive, &result);
    benchmark::DoNotOptimize(result.dead_reckoning.east_aligned_m.data());
  }
  state.counters["imu_samples"] = static_cast<double>(in.drive.drive.imu.size());
}
BENCHMARK(BM_ClosedFormPipelineHour40Hz)->Unit(benchmark::kMillisecond);

// A fresh result each run: a one-off run pays for its first touch of ~40 MB of series.
void BM_ClosedFormPipelineHour40HzFreshResult(benchmark::State& state) {
  const Inputs& in = HourDrive();
  const nav::closed_form::ClosedFormPipeline pipeline{nav::closed_form::ClosedFormOptions{}};
  for (auto _ : state) {
    nav::closed_form::ClosedFormResult result;
    pipeline.Run(&in.circles.drive, in.drive.drive, &result);
    benchmark::DoNotOptimize(result.dead_reckoning.east_aligned_m.data());
  }
}
BENCHMARK(BM_ClosedFormPipelineHour40HzFreshResult)->Unit(benchmark::kMillisecond);

void BM_ClosedFormMetricsHour40Hz(benchmark::State& state) {
  const Inputs& in = HourDrive();
  nav::closed_form::ClosedFormResult result;
  nav::closed_form::ClosedFormPipeline(nav::closed_form::ClosedFormOptions{})
      .Run(&in.circles.drive, in.drive.drive, &result);
  for (auto _ : state) {
    const nav::metrics::MetricsTable table =
        nav::metrics::EvaluateClosedForm(result, nav::metrics::ClosedFormMetricsOptions{});
    benchmark::DoNotOptimize(table.rows.data());
  }
}
BENCHMARK(BM_ClosedFormMetricsHour40Hz)->Unit(benchmark::kMillisecond);

}  // namespace
