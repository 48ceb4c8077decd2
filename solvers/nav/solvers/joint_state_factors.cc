#include "nav/solvers/joint_state_factors.h"

#include <algorithm>

#include "nav/solvers/angle.h"

namespace nav::solvers {

JointStateManifold::JointStateManifold(const std::array<bool, kStateSize>& held) {
  for (int c = 0; c < kStateSize; ++c) {
    if (!held[static_cast<std::size_t>(c)]) free_.push_back(c);
  }
}

// x+ = x; x+_c = x_c + delta_t for the t-th free coordinate c; the yaw wrapped.
bool JointStateManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  std::copy(x, x + kStateSize, x_plus_delta);
  for (std::size_t t = 0; t < free_.size(); ++t) x_plus_delta[free_[t]] += delta[t];
  x_plus_delta[kStateYaw] = NormalizeAngle(x_plus_delta[kStateYaw]);
  return true;
}

// d(x+)/d(delta) at delta = 0: the 6 x k selection matrix (row-major).
bool JointStateManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  const int k = TangentSize();
  std::fill(jacobian, jacobian + kStateSize * k, 0.0);
  for (int t = 0; t < k; ++t) jacobian[free_[static_cast<std::size_t>(t)] * k + t] = 1.0;
  return true;
}

// tangent = ambient * PlusJacobian: the free columns of the (num_rows x 6) ambient matrix.
bool JointStateManifold::RightMultiplyByPlusJacobian(const double* /*x*/, int num_rows,
                                                     const double* ambient_matrix,
                                                     double* tangent_matrix) const {
  const int k = TangentSize();
  for (int row = 0; row < num_rows; ++row) {
    for (int t = 0; t < k; ++t) {
      tangent_matrix[row * k + t] =
          ambient_matrix[row * kStateSize + free_[static_cast<std::size_t>(t)]];
    }
  }
  return true;
}

// (y - x) on the free coordinates, the yaw difference wrapped.
bool JointStateManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  for (std::size_t t = 0; t < free_.size(); ++t) {
    const int c = free_[t];
    y_minus_x[t] = c == kStateYaw ? NormalizeAngle(y[c] - x[c]) : y[c] - x[c];
  }
  return true;
}

// d(y - x)/dy at y = x: the k x 6 selection matrix (row-major), PlusJacobian's transpose.
bool JointStateManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  const int k = TangentSize();
  std::fill(jacobian, jacobian + k * kStateSize, 0.0);
  for (int t = 0; t < k; ++t) jacobian[t * kStateSize + free_[static_cast<std::size_t>(t)]] = 1.0;
  return true;
}

}  // namespace nav::solvers
