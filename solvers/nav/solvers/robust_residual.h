// A robust loss applied inside a cost functor, for functors that evaluate many independent
// measurements in one residual block (a ceres::LossFunction would act on the whole block).
//
// For a whitened residual r and the loss rho of nav::solvers::LossSettings, the functor returns
//   r~ = sign(r) sqrt(rho(r^2)),
// so sum r~^2 = sum rho(r^2): the same cost Ceres minimises with a LossFunction per measurement.
//   huber:  r~ = r                                  for |r| <= k
//           r~ = sign(r) sqrt(2 k |r| - k^2)        otherwise
//   cauchy: r~ = r sqrt(log(1 + x) / x), x = r^2 / k^2 (series 1 - x/2 + x^2/3 for tiny x)
// Both are continuously differentiable in r, so Gauss-Newton on r~ is well defined.
#pragma once

#include <cmath>

namespace nav::solvers {

enum class RobustKind { kNone, kHuber, kCauchy };

template <typename T>
T RobustifyResidual(const T& r, RobustKind kind, double scale) {
  using std::log1p;
  using std::sqrt;
  switch (kind) {
    case RobustKind::kNone:
      return r;
    case RobustKind::kHuber: {
      const T magnitude = r < T(0.0) ? -r : r;
      if (magnitude <= T(scale)) return r;
      const T robust = sqrt(T(2.0 * scale) * magnitude - T(scale * scale));
      return r < T(0.0) ? -robust : robust;
    }
    case RobustKind::kCauchy: {
      const T x = r * r / T(scale * scale);
      if (x < T(1e-8)) return r * (T(1.0) - x / T(4.0));  // sqrt(1 - x/2 + ...) to first order
      return r * sqrt(log1p(x) / x);
    }
  }
  return r;
}

}  // namespace nav::solvers
