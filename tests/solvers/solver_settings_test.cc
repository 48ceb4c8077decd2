// SolverSettings -> ceres::Solver::Options (solver_settings.h): the names a user types on the
// command line map to Ceres' enums, and a bad name or count is an error naming it.
#include <memory>
#include <stdexcept>

#include <ceres/autodiff_cost_function.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {
namespace {

TEST(SolverSettings, NamesMapToCeresOptions) {
  SolverSettings s;
  const ceres::Solver::Options defaults = MakeSolverOptions(s);
  EXPECT_EQ(defaults.linear_solver_type, ceres::SPARSE_NORMAL_CHOLESKY);
  EXPECT_EQ(defaults.trust_region_strategy_type, ceres::LEVENBERG_MARQUARDT);
  EXPECT_EQ(defaults.num_threads, 1);  // solves evaluate on one thread whatever `threads` is
  s.trust_region = "dogleg";
  s.linear_solver = "dense_qr";
  s.threads = 2;
  const ceres::Solver::Options set = MakeSolverOptions(s);
  EXPECT_EQ(set.trust_region_strategy_type, ceres::DOGLEG);
  EXPECT_EQ(set.linear_solver_type, ceres::DENSE_QR);
  EXPECT_EQ(set.num_threads, 1);
}

TEST(SolverSettings, BadValuesThrow) {
  SolverSettings s;
  s.trust_region = "line_search";
  EXPECT_THROW(MakeSolverOptions(s), Error);
  s = SolverSettings();
  s.linear_solver = "cholesky";
  EXPECT_THROW(MakeSolverOptions(s), Error);
  s = SolverSettings();
  s.max_iterations = 0;
  EXPECT_THROW(MakeSolverOptions(s), Error);
}

// A Rosenbrock valley: a solve of a few dozen iterations from (-1.2, 1).
struct Rosenbrock {
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    residual[0] = T(10.0) * (x[1] - x[0] * x[0]);
    residual[1] = T(1.0) - x[0];
    return true;
  }
};

struct CountingCallback : ceres::IterationCallback {
  int calls = 0;
  int throw_at = -1;  // throws at this call (-1: never)
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (++calls == throw_at) throw std::runtime_error("stop");
    return ceres::SOLVER_CONTINUE;
  }
};

double SolveRosenbrock(const SolverSettings& s, ceres::Solver::Summary* summary) {
  double x[2] = {-1.2, 1.0};
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Rosenbrock, 2, 2>(new Rosenbrock),
                           nullptr, x);
  ceres::Solve(MakeSolverOptions(s), &problem, summary);
  return x[0];
}

TEST(SolverSettings, IterationCallbackSeesEveryIterationAndCanEndTheSolve) {
  SolverSettings s = DenseSolverSettings();
  auto counter = std::make_shared<CountingCallback>();
  s.iteration_callback = counter;
  ASSERT_EQ(MakeSolverOptions(s).callbacks.size(), 1u);
  ceres::Solver::Summary summary;
  EXPECT_NEAR(SolveRosenbrock(s, &summary), 1.0, 1e-6);
  ASSERT_GT(summary.iterations.size(), 5u);
  EXPECT_EQ(counter->calls, static_cast<int>(summary.iterations.size()));  // iteration 0 too
  // A callback that throws ends the solve there, and the exception reaches the caller.
  auto stopper = std::make_shared<CountingCallback>();
  stopper->throw_at = 3;
  s.iteration_callback = stopper;
  EXPECT_THROW(SolveRosenbrock(s, &summary), std::runtime_error);
  EXPECT_EQ(stopper->calls, 3);
  EXPECT_TRUE(MakeSolverOptions(SolverSettings()).callbacks.empty());
}

}  // namespace
}  // namespace nav::solvers
