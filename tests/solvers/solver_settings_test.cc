// SolverSettings -> ceres::Solver::Options (solver_settings.h): the names a user types on the
// command line map to Ceres' enums, and a bad name or count is an error naming it.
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

}  // namespace
}  // namespace nav::solvers
