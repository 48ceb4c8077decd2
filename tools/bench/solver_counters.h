// Counters shared by the solver benchmarks (solvers_bench.cc, scale_bench.cc).
#pragma once

#include <benchmark/benchmark.h>
#include <ceres/solver.h>

namespace nav::bench {

// Ceres' iterations and its split of the time (wall-clock seconds: equal to CPU on an idle
// machine), and the shares of the Jacobian evaluation and the linear solver.
inline void SolverCounters(benchmark::State& state, const ceres::Solver::Summary& summary) {
  state.counters["ceres_iterations"] = static_cast<double>(summary.iterations.size());
  state.counters["jacobian_s"] = summary.jacobian_evaluation_time_in_seconds;
  state.counters["residual_s"] = summary.residual_evaluation_time_in_seconds;
  state.counters["linear_solver_s"] = summary.linear_solver_time_in_seconds;
  state.counters["preprocessor_s"] = summary.preprocessor_time_in_seconds;
  state.counters["ceres_total_s"] = summary.total_time_in_seconds;
  if (summary.total_time_in_seconds > 0.0) {
    state.counters["jacobian_share"] =
        summary.jacobian_evaluation_time_in_seconds / summary.total_time_in_seconds;
    state.counters["linear_solver_share"] =
        summary.linear_solver_time_in_seconds / summary.total_time_in_seconds;
  }
}

}  // namespace nav::bench
