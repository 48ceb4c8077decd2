#include "nav/solvers/observability.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>
#include <Eigen/Eigenvalues>

#include "nav/core/error.h"

namespace nav::solvers {
namespace {

constexpr int kMaxDenseColumns = 4000;
constexpr double kNullSpaceRatio = 1e-7;  // of singular values (1e-14 of eigenvalues)

Eigen::MatrixXd DenseFromCrs(const ceres::CRSMatrix& crs) {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) dense(row, crs.cols[k]) = crs.values[k];
  }
  return dense;
}

}  // namespace

ObservabilityReport AnalyseObservability(ceres::Problem& problem,
                                         const std::vector<ParameterBlockInfo>& blocks,
                                         const std::vector<ceres::ResidualBlockId>& data_residuals,
                                         double variance_factor) {
  ObservabilityReport report;
  ceres::Problem::EvaluateOptions options;
  std::vector<double> tolerances;
  std::vector<double> to_si;
  for (const auto& info : blocks) {
    if (problem.IsParameterBlockConstant(info.block)) continue;
    if (static_cast<int>(info.names.size()) != problem.ParameterBlockTangentSize(info.block) ||
        info.names.size() != info.tolerances.size()) {
      throw Error("observability: parameter names do not match the tangent size of their block");
    }
    options.parameter_blocks.push_back(info.block);
    for (std::size_t i = 0; i < info.names.size(); ++i) {
      report.parameters.push_back({info.names[i], 0.0, info.tolerances[i] * info.unit_to_si, true});
      tolerances.push_back(info.tolerances[i]);
      to_si.push_back(info.unit_to_si);
    }
  }
  const int columns = static_cast<int>(tolerances.size());
  if (columns == 0) {
    report.message = "no free parameters";
    return report;
  }
  if (columns > kMaxDenseColumns) {
    throw Error("observability analysis is dense and limited to " +
                std::to_string(kMaxDenseColumns) + " parameters (got " + std::to_string(columns) +
                ")");
  }
  options.residual_blocks = data_residuals;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(options, nullptr, nullptr, nullptr, &crs)) {
    throw Error("observability: the problem could not be evaluated at its solution");
  }
  Eigen::MatrixXd jacobian = DenseFromCrs(crs);
  for (int j = 0; j < columns; ++j) jacobian.col(j) *= tolerances[j];

  // Eigen-decomposition of the scaled information J_s^T J_s = V S^2 V^T (small: columns x
  // columns), so Cov_s = V S^-2 V^T.
  const Eigen::MatrixXd information = jacobian.transpose() * jacobian;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(information);
  const Eigen::VectorXd eigenvalues = eigen.eigenvalues().cwiseMax(0.0);  // ascending
  const Eigen::VectorXd singular = eigenvalues.cwiseSqrt();
  const double largest = singular(columns - 1);
  const double smallest = singular(0);
  report.reciprocal_condition = largest > 0.0 ? smallest / largest : 0.0;
  const Eigen::MatrixXd& v = eigen.eigenvectors();
  for (int j = 0; j < columns; ++j) {
    double variance = 0.0;  // in units of tolerance^2
    for (int i = 0; i < singular.size(); ++i) {
      const double weight = v(j, i) * v(j, i);
      if (singular(i) <= kNullSpaceRatio * largest) {
        if (weight > 1e-6) variance = std::numeric_limits<double>::infinity();
      } else {
        variance += weight / (singular(i) * singular(i));
      }
    }
    ParameterObservability& parameter = report.parameters[j];
    parameter.data_std = std::sqrt(variance * variance_factor) * tolerances[j] * to_si[j];
    parameter.observable = variance * variance_factor <= 1.0;
    if (!parameter.observable) report.unobservable.push_back(parameter.name);
  }
  if (report.unobservable.empty()) {
    report.message = "all parameters observable from the data";
  } else {
    std::ostringstream message;
    message << "unobservable from the data (standard deviation above tolerance): ";
    bool first = true;
    for (const auto& parameter : report.parameters) {
      if (parameter.observable) continue;
      message << (first ? "" : ", ") << parameter.name << " (std " << parameter.data_std << " > "
              << parameter.tolerance << ")";
      first = false;
    }
    report.message = message.str();
  }
  return report;
}

std::optional<Eigen::MatrixXd> TangentCovariance(ceres::Problem& problem,
                                                 const std::vector<double*>& blocks,
                                                 std::string* error, bool dense) {
  std::vector<const double*> const_blocks;
  std::vector<int> sizes;
  int total = 0;
  for (double* block : blocks) {
    if (problem.IsParameterBlockConstant(block)) continue;
    const_blocks.push_back(block);
    sizes.push_back(problem.ParameterBlockTangentSize(block));
    total += sizes.back();
  }
  if (dense) {
    // (J^T J)^-1 of the whole problem's Jacobian in the tangent space (priors included), from its
    // eigen-decomposition; rank deficient when the smallest eigenvalue is below 1e-14 of the
    // largest (the reciprocal condition number DENSE_SVD would test, squared: eigenvalues of
    // J^T J are squared singular values). One pass over a tall, thin Jacobian instead of a thin
    // SVD that also forms U.
    ceres::Problem::EvaluateOptions evaluate;
    evaluate.parameter_blocks.assign(blocks.begin(), blocks.end());
    evaluate.parameter_blocks.erase(
        std::remove_if(evaluate.parameter_blocks.begin(), evaluate.parameter_blocks.end(),
                       [&](double* b) { return problem.IsParameterBlockConstant(b); }),
        evaluate.parameter_blocks.end());
    ceres::CRSMatrix crs;
    if (!problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &crs)) {
      if (error) *error = "covariance unavailable: the problem could not be evaluated";
      return std::nullopt;
    }
    Eigen::MatrixXd information = Eigen::MatrixXd::Zero(total, total);
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int a = crs.rows[r]; a < crs.rows[r + 1]; ++a) {
        for (int b = crs.rows[r]; b < crs.rows[r + 1]; ++b) {
          information(crs.cols[a], crs.cols[b]) += crs.values[a] * crs.values[b];
        }
      }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(information);
    const Eigen::VectorXd values = eigen.eigenvalues();
    if (!(values(0) > 1e-14 * values(values.size() - 1))) {
      if (error) *error = "covariance unavailable: the problem is rank deficient at the solution";
      return std::nullopt;
    }
    return Eigen::MatrixXd(eigen.eigenvectors() * values.cwiseInverse().asDiagonal() *
                           eigen.eigenvectors().transpose());
  }
  ceres::Covariance::Options options;
  // SPARSE_QR fails on a rank-deficient Jacobian instead of hiding the null space.
  options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t a = 0; a < const_blocks.size(); ++a) {
    for (std::size_t b = a; b < const_blocks.size(); ++b) {
      pairs.emplace_back(const_blocks[a], const_blocks[b]);
    }
  }
  if (!covariance.Compute(pairs, &problem)) {
    if (error) *error = "covariance unavailable: the problem is rank deficient at the solution";
    return std::nullopt;
  }
  Eigen::MatrixXd joint(total, total);
  int row = 0;
  for (std::size_t a = 0; a < const_blocks.size(); ++a) {
    int col = row;
    for (std::size_t b = a; b < const_blocks.size(); ++b) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> part(sizes[a],
                                                                                  sizes[b]);
      covariance.GetCovarianceBlockInTangentSpace(const_blocks[a], const_blocks[b], part.data());
      joint.block(row, col, sizes[a], sizes[b]) = part;
      joint.block(col, row, sizes[b], sizes[a]) = part.transpose();
      col += sizes[b];
    }
    row += sizes[a];
  }
  return joint;
}

}  // namespace nav::solvers
