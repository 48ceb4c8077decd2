// Ceres solver settings shared by every problem in nav::solvers, as options a user can set on the
// command line and in config files.
#pragma once

#include <string>

#include <ceres/solver.h>

namespace nav::solvers {

struct SolverSettings {
  // "sparse_normal_cholesky" (default, SuiteSparse when available), "dense_qr",
  // "dense_normal_cholesky", "sparse_schur", "iterative_schur", "cgnr".
  std::string linear_solver = "sparse_normal_cholesky";
  // "suite_sparse" | "eigen_sparse" | "accelerate_sparse" | "cx_sparse": backend for sparse
  // solvers.
  std::string sparse_backend = "suite_sparse";
  int max_iterations = 100;
  int threads = 1;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  bool report_progress = false;  // Ceres' per-iteration log to stdout
};

// Builds Ceres options from the settings; throws nav::Error naming the bad value otherwise.
ceres::Solver::Options MakeSolverOptions(const SolverSettings& settings);

}  // namespace nav::solvers
