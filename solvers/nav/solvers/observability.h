// Which parameters of a solved problem the data actually determine, and their covariance.
//
// Observability is judged from the data alone (priors excluded): with J the whitened Jacobian of
// the data residuals in the tangent space at the solution, each column scaled by its parameter's
// tolerance t_j (the standard deviation above which the parameter counts as undetermined, in the
// parameter's unit), the data-only covariance in those units is (J_s^T J_s)^+ with
// J_s = J diag(t). Its diagonal is the squared standard deviation of each parameter relative to
// its tolerance; a parameter is unobservable when that ratio exceeds 1, or when it lies in the
// numerical null space of J_s (singular values below 1e-7 of the largest). Marginal standard
// deviations include every weak combination the parameter takes part in, so a hard-iron z offset
// that trades off against the field magnitude is flagged even though neither column is zero.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <ceres/problem.h>
#include <Eigen/Core>

namespace nav::solvers {

// One parameter block with a name and a tolerance for each of its tangent coordinates (free
// coordinates only: coordinates held by a SubsetManifold are left out, in order).
struct ParameterBlockInfo {
  double* block = nullptr;
  std::vector<std::string> names;
  std::vector<double> tolerances;  // in the coordinate's unit; must be > 0
  double unit_to_si = 1.0;         // the report's data_std and tolerance are multiplied by this
};

struct ParameterObservability {
  std::string name;
  double data_std = 0.0;   // standard deviation from the data alone (infinity in the null space)
  double tolerance = 0.0;  // data_std above this: unobservable
  bool observable = true;
};

struct ObservabilityReport {
  std::vector<ParameterObservability> parameters;
  std::vector<std::string> unobservable;  // names of the parameters flagged
  double reciprocal_condition = 0.0;      // smallest / largest singular value of J_s
  std::string message;                    // one line for people
  bool AllObservable() const { return unobservable.empty(); }
};

// Analyses the problem's current point. `data_residuals` are the residual blocks that come from
// measurements (priors left out). Dense: meant for problems with at most a few thousand tangent
// coordinates; throws nav::Error above 4000. `variance_factor` scales the data-only covariance
// (the a-posteriori 2 cost / (N - k) when the noise sigma itself is uncertain; 1 otherwise).
ObservabilityReport AnalyseObservability(ceres::Problem& problem,
                                         const std::vector<ParameterBlockInfo>& blocks,
                                         const std::vector<ceres::ResidualBlockId>& data_residuals,
                                         double variance_factor = 1.0);

// Joint covariance of `blocks` in their tangent spaces (rows and columns in block order), from
// ceres::Covariance over the whole problem (priors included). Returns std::nullopt and sets
// *error when Ceres finds the problem rank deficient or fails; never aborts.
// `dense`: the inverse of J^T J from the problem's own Jacobian (observability.cc: rank
// deficient below 1e-14 reciprocal condition) instead of ceres::Covariance with SPARSE_QR;
// much cheaper for a few parameters and many residuals (the magnetometer fit).
std::optional<Eigen::MatrixXd> TangentCovariance(ceres::Problem& problem,
                                                 const std::vector<double*>& blocks,
                                                 std::string* error, bool dense = false);

}  // namespace nav::solvers
