// nav sweep over the embedded ~15-minute simulated drive (datasets/default): 200 closed-form runs
// (a 10 x 20 grid of complementary-filter cutoff and vibration threshold) and 100 joint-smoother
// runs (Latin hypercube over its noise densities and GPS loss scale), on 2 threads, each run
// single-threaded. Wall time of the whole sweep: loading once, every run, fsync'ed records, the
// merge into results.csv and summary.csv.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sweep.h"

namespace {

namespace fs = std::filesystem;

std::string DriveSection() {
  const std::string d = std::string(NAV_SOURCE_DIR) + "/datasets/default/";
  return "[drive.embedded]\ncalibration = " + d + "circles.bag\nlog = " + d +
         "drive.bag\ntruth = " + d + "drive.truth.csv\ntruth-gps = " + d + "drive.truth_gps.csv\n";
}

void RunSweep(benchmark::State& state, const std::string& body, std::size_t expected_runs) {
  const fs::path dir = fs::temp_directory_path() / "nav_sweep_bench";
  fs::create_directories(dir);
  const std::string spec_path = (dir / "bench.spec").string();
  std::ofstream(spec_path) << body << DriveSection();
  const nav::sweep::SweepSpec spec = nav::sweep::ReadSpec(spec_path);
  nav::sweep::ExecuteOptions options;
  options.jobs = static_cast<int>(state.range(0));
  options.progress = false;
  std::size_t failed = 0;
  for (auto _ : state) {
    fs::remove_all(dir / "out");
    const nav::sweep::ExecuteSummary s = nav::sweep::Execute(spec, (dir / "out").string(), options);
    nav::sweep::Collect((dir / "out").string());
    if (s.done != expected_runs) state.SkipWithError("not every run finished");
    failed = s.failed;
  }
  state.counters["runs"] = static_cast<double>(expected_runs);
  state.counters["failed"] = static_cast<double>(failed);
  fs::remove_all(dir);
}

void BM_SweepClosedForm200(benchmark::State& state) {
  RunSweep(state,
           "pipeline = closed-form\ndesign = grid\n[base]\ncf-mode = first-order\n[vary]\n"
           "cf-cutoff = log:0.002:0.5:10\nvibration-threshold = lin:0:0.6:20\n",
           200);
}
BENCHMARK(BM_SweepClosedForm200)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

void BM_SweepOptimised100(benchmark::State& state) {
  RunSweep(state,
           "pipeline = optimised\ndesign = lhs\nsamples = 100\nseed = 7\n[vary]\n"
           "motion-noise = log:0.01:0.5:5\ngyro-noise = log:1e-4:1e-2:5\n"
           "accel-noise = log:0.005:0.2:5\nmag-heading-noise = log:0.001:0.05:5\n"
           "gps-loss-scale = log:0.5:8:5\n",
           100);
}
BENCHMARK(BM_SweepOptimised100)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
