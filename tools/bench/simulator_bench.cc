// Simulator speed: a 4-hour drive at 200 Hz (2.88 million IMU samples, 14,400 GPS fixes) on a
// looped city route must generate in under 10 s (docs/benchmarks.md, "Simulator").
//   ./build/tools/bench/nav_bench --benchmark_filter=Simulate
#include <benchmark/benchmark.h>

#include <string>

#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace {

// A 2.2 km block with turns, a roundabout and stops, driven as many laps as 4 hours need.
const char* kCityLoop = R"(
speed 13
straight 400
turn left 12 90
straight 250
stop 20
turn right 15 90
straight 300
roundabout 14 90
straight 350
turn left 10 90
stop 15
straight 300
turn left 20 90
straight 150
turn left 12 90
straight 100
laps 60
)";

void RunSimulation(benchmark::State& state, bool raw_sentences) {
  const nav::sim::Route route = nav::sim::ParseRouteText(kCityLoop, "city-loop", 13.0);
  nav::sim::SimulationConfig config;
  config.imu.rate_hz = 200.0;
  config.duration_s = 4.0 * 3600.0;
  config.raw_sentences = raw_sentences;
  for (auto _ : state) {
    nav::sim::SimulatedDrive sim = nav::sim::Simulate(config, route);
    benchmark::DoNotOptimize(sim.drive.imu.samples.data());
    state.counters["imu_samples"] = static_cast<double>(sim.drive.imu.size());
    state.counters["gps_fixes"] = static_cast<double>(sim.drive.gps.size());
  }
}

// The default (no raw sentences kept; writers format them) and with $VNYMR/$GPGGA text kept.
void BM_Simulate4h200Hz(benchmark::State& state) { RunSimulation(state, false); }
void BM_Simulate4h200HzWithSentences(benchmark::State& state) { RunSimulation(state, true); }

}  // namespace

BENCHMARK(BM_Simulate4h200Hz)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_Simulate4h200HzWithSentences)->Unit(benchmark::kSecond)->Iterations(1);
