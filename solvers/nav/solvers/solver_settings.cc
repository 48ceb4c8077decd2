#include "nav/solvers/solver_settings.h"

#include <cmath>
#include <string>

#include "nav/core/error.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__)
#include <dlfcn.h>
#include <suitesparse/cholmod.h>
#endif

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
  if (!ceres::StringToTrustRegionStrategyType(settings.trust_region,
                                              &options.trust_region_strategy_type)) {
    throw Error("unknown trust region '" + settings.trust_region +
                "': expected levenberg_marquardt or dogleg");
  }
  if (settings.max_iterations <= 0) throw Error("max iterations must be positive");
  if (settings.threads <= 0) throw Error("threads must be positive");
  options.max_num_iterations = settings.max_iterations;
  // Determinism: Ceres evaluates the residual blocks on num_threads threads and adds up each
  // thread's partial cost and gradient in an order that depends on the thread count and the
  // scheduling, so a second thread changes the last bits of every cost; the trust-region steps
  // follow, and on weakly held directions the difference grows (1e-7 in the soft-iron terms of
  // the planar magnetometer fit). Every solve therefore evaluates on one thread, and its result
  // is bit-identical whatever `threads` is; `threads` goes to work whose result does not depend
  // on it (the covariance columns, joint_smoother.cc). One thread is also the fastest for the
  // smoothers (docs/benchmarks-history.md, "Joint smoother growth, orderings,
  // threads and determinism").
  options.num_threads = 1;
  options.function_tolerance = settings.function_tolerance;
  options.gradient_tolerance = settings.gradient_tolerance;
  options.parameter_tolerance = settings.parameter_tolerance;
  options.minimizer_progress_to_stdout = settings.report_progress;
  return options;
}

}  // namespace nav::solvers

namespace nav::solvers {

ceres::LossFunction* MakeLoss(const LossSettings& settings) {
  if (settings.type == "none") return nullptr;
  RequirePositive(settings.scale, "loss scale for '" + settings.type + "'");
  if (settings.type == "huber") return new ceres::HuberLoss(settings.scale);
  if (settings.type == "cauchy") return new ceres::CauchyLoss(settings.scale);
  throw Error("unknown loss '" + settings.type + "': expected none, huber or cauchy");
}

void RequirePositive(double value, const std::string& what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw Error(what + " must be positive and finite (got " + std::to_string(value) + ")");
  }
}

double SampleSigma(double density, double dt_s, const std::string& what) {
  RequirePositive(density, what);
  RequirePositive(dt_s, "sample interval for " + what);
  return density / std::sqrt(dt_s);
}

double RandomWalkSigma(double density, double dt_s, const std::string& what) {
  RequirePositive(density, what);
  RequirePositive(dt_s, "interval for " + what);
  return density * std::sqrt(dt_s);
}

void KeepLargeBuffersInTheHeap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);              // no mmap per large block: the heap serves them
  mallopt(M_TRIM_THRESHOLD, 1 << 30);  // return the heap's free top to the kernel above 1 GiB
#endif
}

}  // namespace nav::solvers

namespace nav::solvers {

double CholmodSupernodalSwitch(double matrix_nonzeros) {
  // CHOLMOD's default: supernodal from 40 flops per entry of L.
  return matrix_nonzeros >= kCholmodLargeMatrixNonzeros ? 10.0 : 40.0;
}

}  // namespace nav::solvers

#if defined(__linux__)
// Ceres' sparse normal Cholesky analyses J^T J with cholmod_analyze (CHOLMOD's natural ordering
// after Ceres' own AMD) and leaves CHOLMOD's choice between its simplicial and supernodal
// factorisations at "auto"; Ceres 2.1 has no setting for it. This definition takes precedence
// over libcholmod's (Ceres is linked into the executable and calls it by name), sets CHOLMOD's
// switch by CholmodSupernodalSwitch and calls libcholmod's cholmod_analyze, found with
// dlsym(RTLD_NEXT). Every other CHOLMOD setting stays Ceres'. (docs/benchmarks-history.md,
// "2026-12-15 06:00-09:10 UTC: joint smoother growth".)
extern "C" cholmod_factor* cholmod_analyze(cholmod_sparse* matrix, cholmod_common* common) {
  using Analyze = cholmod_factor* (*)(cholmod_sparse*, cholmod_common*);
  static const auto library_analyze =
      reinterpret_cast<Analyze>(dlsym(RTLD_NEXT, "cholmod_analyze"));
  if (library_analyze == nullptr) {
    if (common != nullptr) common->status = CHOLMOD_NOT_INSTALLED;
    return nullptr;
  }
  if (matrix != nullptr && common != nullptr) {
    common->supernodal_switch =
        nav::solvers::CholmodSupernodalSwitch(static_cast<double>(cholmod_nnz(matrix, common)));
  }
  return library_analyze(matrix, common);
}
#endif
