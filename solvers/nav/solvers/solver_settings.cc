#include "nav/solvers/solver_settings.h"

#include "nav/core/error.h"

namespace nav::solvers {

ceres::Solver::Options MakeSolverOptions(const SolverSettings& settings) {
  ceres::Solver::Options options;
  if (!ceres::StringToLinearSolverType(settings.linear_solver, &options.linear_solver_type)) {
    throw Error("unknown linear solver '" + settings.linear_solver +
                "': expected sparse_normal_cholesky, dense_qr, dense_normal_cholesky, "
                "sparse_schur, iterative_schur or cgnr");
  }
  if (!ceres::StringToSparseLinearAlgebraLibraryType(settings.sparse_backend,
                                                     &options.sparse_linear_algebra_library_type)) {
    throw Error("unknown sparse backend '" + settings.sparse_backend +
                "': expected suite_sparse or eigen_sparse");
  }
  if (settings.max_iterations <= 0) throw Error("max iterations must be positive");
  if (settings.threads <= 0) throw Error("threads must be positive");
  options.max_num_iterations = settings.max_iterations;
  options.num_threads = settings.threads;
  options.function_tolerance = settings.function_tolerance;
  options.gradient_tolerance = settings.gradient_tolerance;
  options.parameter_tolerance = settings.parameter_tolerance;
  options.minimizer_progress_to_stdout = settings.report_progress;
  return options;
}

}  // namespace nav::solvers
