// The joint smoother's state block: its manifold (held coordinates, the wrapped yaw) and the
// adapters that wire the existing cost functors to it.
#include "nav/solvers/joint_state_factors.h"

#include <cmath>
#include <memory>

#include <ceres/manifold_test_utils.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "jacobian_check.h"

namespace nav::solvers {
namespace {

using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::Vector;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

TEST(JointStateManifold, InvariantsHoldWithAndWithoutHeldCoordinates) {
  Vector x(6), y(6);
  x << 120.0, -40.0, 3.0, 12.5, 1e-3, -0.02;
  y << 118.0, -41.5, -3.1, 13.0, 2e-3, -0.01;  // the yaw across the +-pi cut
  {
    const JointStateManifold manifold;
    EXPECT_EQ(manifold.AmbientSize(), 6);
    EXPECT_EQ(manifold.TangentSize(), 6);
    Vector delta(6);
    delta << 0.5, -0.25, 0.3, -0.1, 1e-4, 2e-3;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
  {
    // Position and yaw held (no GPS, no magnetometer): tangent [v, b_g, b_a].
    const JointStateManifold manifold({true, true, true, false, false, false});
    EXPECT_EQ(manifold.TangentSize(), 3);
    Vector delta(3);
    delta << -0.1, 1e-4, 2e-3;
    Vector y_held = y;
    y_held.head<3>() = x.head<3>();  // Plus can only reach points with x's held coordinates
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y_held, 1e-9);
  }
}

TEST(JointStateManifold, HeldCoordinatesStayAndYawWraps) {
  const JointStateManifold manifold({true, true, false, false, false, false});
  const double x[6] = {10.0, 20.0, 3.1, 5.0, 0.0, 0.0};
  const double delta[4] = {0.1, 1.0, 2.0, 3.0};  // yaw, v, b_g, b_a
  double out[6];
  ASSERT_TRUE(manifold.Plus(x, delta, out));
  EXPECT_EQ(out[0], 10.0);
  EXPECT_EQ(out[1], 20.0);
  EXPECT_NEAR(out[2], 3.2 - 2.0 * M_PI, 1e-12);
  EXPECT_DOUBLE_EQ(out[3], 6.0);
  EXPECT_DOUBLE_EQ(out[4], 2.0);
  EXPECT_DOUBLE_EQ(out[5], 3.0);
  double minus[4];
  ASSERT_TRUE(manifold.Minus(out, x, minus));
  EXPECT_NEAR(minus[0], 0.1, 1e-12);
  double jacobian[6 * 4];
  ASSERT_TRUE(manifold.PlusJacobian(x, jacobian));
  for (int row = 0; row < 6; ++row) {
    for (int t = 0; t < 4; ++t) EXPECT_EQ(jacobian[row * 4 + t], row == t + 2 ? 1.0 : 0.0);
  }
}

// The interval adapter's rows are the functors' residuals on the state's components.
TEST(JointStateAdapters, IntervalRowsAreTheFunctorsResiduals) {
  const IntervalOnStates f{{0.5, 0.2}, {0.1, 0.5, 0.01}, {1e-4}, {1e-3}};
  const double xi[6] = {1.0, 2.0, 0.3, 10.0, 2e-3, 0.05};
  const double xj[6] = {5.5, 4.0, 0.35, 11.0, 2.5e-3, 0.051};
  double r[5];
  ASSERT_TRUE(f(xi, xj, r));
  double motion[2], gyro[1], bg[1], ba[1];
  f.motion(xi, xj, xi + 2, xj + 2, xi + 3, xj + 3, motion);
  f.gyro(xi + 2, xj + 2, xi + 4, gyro);
  f.gyro_bias_walk(xi + 4, xj + 4, bg);
  f.accel_bias_walk(xi + 5, xj + 5, ba);
  EXPECT_DOUBLE_EQ(r[0], motion[0]);
  EXPECT_DOUBLE_EQ(r[1], motion[1]);
  EXPECT_DOUBLE_EQ(r[2], gyro[0]);
  EXPECT_DOUBLE_EQ(r[3], bg[0]);
  EXPECT_DOUBLE_EQ(r[4], ba[0]);
  const std::unique_ptr<ceres::CostFunction> cost(IntervalOnStates::Create(f));
  testing::ExpectJacobiansMatchNumeric(*cost, {{xi, xi + 6}, {xj, xj + 6}});
}

TEST(JointStateAdapters, AccelerometerAdaptersPickSpeedAndBiases) {
  const ForwardAccelResidual forward{0.6, 0.05, 0.01, 0.5, 9.81, 0.03};
  const double xi[6] = {0.0, 0.0, 0.3, 10.0, 2e-3, 0.05};
  const double xj[6] = {5.0, 1.0, 0.35, 10.4, 2e-3, 0.05};
  const double tilt0[2] = {0.01, -0.02}, tilt1[2] = {0.012, -0.018};
  const double geometry[3] = {0.3, 0.01, 0.02};
  double r = 0.0, expected = 0.0;
  ASSERT_TRUE(ForwardAccelOnStates{forward}(xi, xj, tilt0, tilt1, geometry, &r));
  forward(xi + 3, xj + 3, xi + 5, xi + 4, tilt0, tilt1, geometry, &expected);
  EXPECT_DOUBLE_EQ(r, expected);
  const JointLateralAccelResidual lateral{0.2, 0.05, 0.01, 0.5, 9.81, 0.03};
  double both[2] = {0.0, 0.0};
  ASSERT_TRUE((AccelerometersOnStates{{forward}, lateral}(xi, xj, tilt0, tilt1, geometry, both)));
  EXPECT_DOUBLE_EQ(both[0], r);
  lateral(xi + 3, xj + 3, xi + 4, tilt0, tilt1, geometry, &expected);
  EXPECT_DOUBLE_EQ(both[1], expected);
  const std::unique_ptr<ceres::CostFunction> cost(AccelerometersOnStates::Create(forward, lateral));
  testing::ExpectJacobiansMatchNumeric(*cost, {{xi, xi + 6},
                                               {xj, xj + 6},
                                               {tilt0, tilt0 + 2},
                                               {tilt1, tilt1 + 2},
                                               {geometry, geometry + 3}});
}

}  // namespace
}  // namespace nav::solvers
