// Ceres solver settings shared by every problem in nav::solvers, as options a user can set on the
// command line and in config files.
#pragma once

#include <string>

#include <ceres/loss_function.h>
#include <ceres/solver.h>

namespace nav::solvers {

struct SolverSettings {
  // "sparse_normal_cholesky" (default, SuiteSparse when available), "dense_qr",
  // "dense_normal_cholesky", "sparse_schur", "iterative_schur", "cgnr".
  std::string linear_solver = "sparse_normal_cholesky";
  // "suite_sparse" | "eigen_sparse" | "accelerate_sparse" | "cx_sparse": backend for sparse
  // solvers.
  std::string sparse_backend = "suite_sparse";
  // "levenberg_marquardt" (default) or "dogleg": Ceres' trust-region strategy. Dogleg keeps the
  // factorisation of J^T J after a rejected step (only the radius changes), Levenberg-Marquardt
  // factorises again with a new damping.
  std::string trust_region = "levenberg_marquardt";
  int max_iterations = 100;
  // Threads for work whose result does not depend on their number (the joint smoother's
  // covariance columns). Ceres' minimizer always evaluates on one thread (MakeSolverOptions), so
  // results are bit-identical for every value.
  int threads = 1;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  bool report_progress = false;  // Ceres' per-iteration log to stdout
};

// Builds Ceres options from the settings; throws nav::Error naming the bad value otherwise.
ceres::Solver::Options MakeSolverOptions(const SolverSettings& settings);

}  // namespace nav::solvers

namespace nav::solvers {

// A robust loss for one factor family. `scale` is in units of the whitened residual (sigmas):
// residuals below it are treated as inliers (quadratic), larger ones are down-weighted.
//   "none":   rho(s) = s
//   "huber":  rho(s) = s                          for s <= scale^2
//             rho(s) = 2 scale sqrt(s) - scale^2  otherwise
//   "cauchy": rho(s) = scale^2 log(1 + s / scale^2)
// with s the squared whitened residual, as in ceres::HuberLoss / ceres::CauchyLoss.
struct LossSettings {
  std::string type = "huber";
  double scale = 3.0;
};

// The ceres::LossFunction for the settings (nullptr for "none"); throws nav::Error on an unknown
// type or a scale <= 0. The problem takes ownership.
ceres::LossFunction* MakeLoss(const LossSettings& settings);

// Throws nav::Error "<what> must be positive (got <value>)" unless value > 0 and finite. Every
// noise parameter goes through this before it is used as a divisor.
void RequirePositive(double value, const std::string& what);

// Discretises a continuous-time white-noise density (unit/sqrt(Hz)) over an interval dt (s):
//   sigma_sample = density / sqrt(dt)      (a sample averages the noise over dt)
// For a random walk driven by that density, the increment over dt has
//   sigma_increment = density * sqrt(dt).
// Both throw nav::Error when density or dt is not positive.
double SampleSigma(double density, double dt_s, const std::string& what);
double RandomWalkSigma(double density, double dt_s, const std::string& what);

}  // namespace nav::solvers

namespace nav::solvers {
// Settings for small dense problems (a handful of global parameters): dense QR.
inline SolverSettings DenseSolverSettings() {
  SolverSettings settings;
  settings.linear_solver = "dense_qr";
  return settings;
}
}  // namespace nav::solvers

namespace nav::solvers {
// Process-wide allocator policy for large solves: call once at the start of main(), before
// any thread. glibc serves every block above its mmap threshold (at most 32 MB) with a fresh
// mmap and unmaps it on free, so a buffer that a solver allocates and frees once per
// iteration comes back as new zeroed pages every time: CHOLMOD's transposed copy of J^T J,
// above that threshold on drives of a few hours at 40 Hz, makes the joint smoother page-fault
// more than linearly in the drive's length. With glibc this serves large blocks from the heap
// (M_MMAP_MAX 0) and keeps up to 1 GiB of freed memory at its top (M_TRIM_THRESHOLD) instead of
// returning it to the kernel at once; peak memory is unchanged. Elsewhere it does nothing.
// (docs/benchmarks-history.md, "2026-12-15 03:20-06:00 UTC: joint smoother growth and
// covariances".)
void KeepLargeBuffersInTheHeap();
}  // namespace nav::solvers

namespace nav::solvers {
// CHOLMOD's choice between its simplicial (up-looking, row by row) and supernodal (dense blocks,
// BLAS) sparse Cholesky: supernodal when the analysis' flops per entry of the factor L reach
// this switch. CHOLMOD's default is 40; the joint smoother's J^T J has about 21 (chained
// keyframe states and ten global parameters coupled to every keyframe), so CHOLMOD factors it
// row by row, and each global parameter's row sweeps all of L; once L outgrows the caches
// (about 36 MB for 1 hour of 40 Hz driving, 145 MB for 4 hours) that costs memory bandwidth
// per keyframe. From kCholmodLargeMatrixNonzeros entries of the matrix (its stored triangle,
// about 2.5 M for that hour) the switch is 10: the joint smoother's large solves factor
// supernodally (measured: docs/benchmarks-history.md, "2026-12-15 06:00-09:10 UTC: joint smoother
// growth"), while the yaw and speed smoothers' chains (3-4 flops per entry, slower supernodally)
// and every smaller problem keep CHOLMOD's default. Applied by nav's definition of cholmod_analyze
// (solver_settings.cc, Linux), which every sparse Cholesky of Ceres in the process calls.
constexpr double kCholmodLargeMatrixNonzeros = 2.0e6;
double CholmodSupernodalSwitch(double matrix_nonzeros);
}  // namespace nav::solvers
