// The closed-form pipeline (docs/closed-form.md) on a 1-hour 40 Hz drive, excluding loading:
// a synthetic but realistic city drive (stops every ~minute, left and right turns, biases, noise,
// hard and soft iron) and a 3-minute circles recording, built once outside the timed loop.
#include <benchmark/benchmark.h>

#include "common/synthetic_drive.h"
#include "nav/closed_form/lanes.h"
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
// state.range(0): ClosedFormOptions::threads (0: the default, the hardware's capped at 2). The CPU
// column is the process' (every thread's), the time column wall time.
void BM_ClosedFormPipelineHour40Hz(benchmark::State& state) {
  const Inputs& in = HourDrive();
  nav::closed_form::ClosedFormOptions options;
  options.threads = static_cast<int>(state.range(0));
  const nav::closed_form::ClosedFormPipeline pipeline{options};
  nav::closed_form::ClosedFormResult result;
  nav::closed_form::PipelineCpu cpu;
  // Summed over the runs [s]: the longest chain, each lane of the three two-lane parts.
  double critical_path_s = 0.0;
  double lane_s[3][2] = {};
  for (auto _ : state) {
    pipeline.Run(&in.circles.drive, in.drive.drive, &result, &cpu);
    benchmark::DoNotOptimize(result.dead_reckoning.east_aligned_m.data());
    critical_path_s += cpu.CriticalPathS();
    const nav::closed_form::LaneCpu* parts[] = {&cpu.extraction, &cpu.heading_speed,
                                                &cpu.reckoning_lateral};
    for (int p = 0; p < 3; ++p) {
      lane_s[p][0] += parts[p]->first_s;
      lane_s[p][1] += parts[p]->second_s;
    }
  }
  // Per run [ms]: the CPU time of the longest chain of steps (what two idle cores need: see
  // PipelineCpu) and of each lane.
  const auto per_run_ms = [&](double total_s) {
    return benchmark::Counter(1e3 * total_s, benchmark::Counter::kAvgIterations);
  };
  state.counters["critical_path_ms"] = per_run_ms(critical_path_s);
  const char* const lane_names[3][2] = {{"extract_1st_half_ms", "extract_2nd_half_ms"},
                                        {"heading_ms", "speed_ms"},
                                        {"reckoning_ms", "lateral_lever_ms"}};
  for (int p = 0; p < 3; ++p) {
    for (int l = 0; l < 2; ++l) state.counters[lane_names[p][l]] = per_run_ms(lane_s[p][l]);
  }
  state.counters["imu_samples"] = static_cast<double>(in.drive.drive.imu.size());
  state.counters["threads"] =
      options.threads > 0 ? options.threads : nav::closed_form::DefaultPipelineThreads();
}
BENCHMARK(BM_ClosedFormPipelineHour40Hz)
    ->ArgName("threads")
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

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
BENCHMARK(BM_ClosedFormPipelineHour40HzFreshResult)
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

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

// The cost of one two-lane part of the pipeline with nothing to do (thread start and join), to
// set against the lanes' CPU times.
void BM_ClosedFormRunTwoLanesEmpty(benchmark::State& state) {
  int count = 0;
  for (auto _ : state) {
    nav::closed_form::RunTwoLanes(
        2, [&] { benchmark::DoNotOptimize(++count); }, [] {});
  }
}
BENCHMARK(BM_ClosedFormRunTwoLanesEmpty)->MeasureProcessCPUTime()->Unit(benchmark::kMicrosecond);

}  // namespace
