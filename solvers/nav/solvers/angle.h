// Angles in Ceres problems: a normalisation that works on Jets, and a 1-D angle manifold.
#pragma once

#include <cmath>

#include <ceres/autodiff_manifold.h>

namespace nav::solvers {

// Wraps to [-pi, pi): a - 2 pi floor((a + pi) / (2 pi)). floor has zero derivative, so on Jets
// the derivative of the wrapped angle is that of a.
template <typename T>
T NormalizeAngle(const T& angle_rad) {
  using std::floor;
  const T two_pi(2.0 * M_PI);
  return angle_rad - two_pi * floor((angle_rad + T(M_PI)) / two_pi);
}

// The circle as a Ceres manifold: Plus(x, d) = wrap(x + d), Minus(y, x) = wrap(y - x), so yaw
// states never leave [-pi, pi) and a step across +-pi is a small step.
struct AngleManifold {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    x_plus_delta[0] = NormalizeAngle(x[0] + delta[0]);
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    y_minus_x[0] = NormalizeAngle(y[0] - x[0]);
    return true;
  }
  static ceres::Manifold* Create() { return new ceres::AutoDiffManifold<AngleManifold, 1, 1>; }
};

}  // namespace nav::solvers
