// The joint smoother's position and state blocks: the adapters that wire the existing cost
// functors to them.
#include "nav/solvers/joint_state_factors.h"

#include <cmath>
#include <memory>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "jacobian_check.h"

namespace nav::solvers {
namespace {

// The interval adapter's rows are the functors' residuals on the state's components.
TEST(JointStateAdapters, IntervalRowsAreTheFunctorsResiduals) {
  const IntervalOnStates f{{0.5, 0.2}, {0.1, 0.5, 0.01}, {1e-4}, {1e-3}};
  const double pi[2] = {1.0, 2.0}, pj[2] = {5.5, 4.0};
  const double xi[4] = {0.3, 10.0, 2e-3, 0.05};
  const double xj[4] = {0.35, 11.0, 2.5e-3, 0.051};
  const double scale[1] = {0.015};
  double r[5];
  ASSERT_TRUE(f(pi, pj, xi, xj, scale, r));
  double motion[2], gyro[1], bg[1], ba[1];
  f.motion(pi, pj, xi, xj, xi + 1, xj + 1, motion);
  f.gyro(xi, xj, xi + 2, scale, gyro);
  f.gyro_bias_walk(xi + 2, xj + 2, bg);
  f.accel_bias_walk(xi + 3, xj + 3, ba);
  EXPECT_DOUBLE_EQ(r[0], motion[0]);
  EXPECT_DOUBLE_EQ(r[1], motion[1]);
  EXPECT_DOUBLE_EQ(r[2], gyro[0]);
  EXPECT_DOUBLE_EQ(r[3], bg[0]);
  EXPECT_DOUBLE_EQ(r[4], ba[0]);
  const std::unique_ptr<ceres::CostFunction> cost(IntervalOnStates::Create(f));
  testing::ExpectJacobiansMatchNumeric(
      *cost, {{pi, pi + 2}, {pj, pj + 2}, {xi, xi + 4}, {xj, xj + 4}, {scale, scale + 1}});
}

TEST(JointStateAdapters, AccelerometerAdaptersPickSpeedAndBiases) {
  const ForwardAccelResidual forward{0.6, 0.05, 0.01, 0.5, 9.81, 0.03};
  const double xi[4] = {0.3, 10.0, 2e-3, 0.05};
  const double xj[4] = {0.35, 10.4, 2e-3, 0.05};
  const double tilt0[2] = {0.01, -0.02}, tilt1[2] = {0.012, -0.018};
  const double geometry[3] = {0.3, 0.01, 0.02};
  double r = 0.0, expected = 0.0;
  ASSERT_TRUE(ForwardAccelOnStates{forward}(xi, xj, tilt0, tilt1, geometry, &r));
  forward(xi + 1, xj + 1, xi + 3, xi + 2, tilt0, tilt1, geometry, &expected);
  EXPECT_DOUBLE_EQ(r, expected);
  const JointLateralAccelResidual lateral{0.2, 0.05, 0.01, 0.5, 9.81, 0.03};
  double both[2] = {0.0, 0.0};
  ASSERT_TRUE((AccelerometersOnStates{{forward}, lateral}(xi, xj, tilt0, tilt1, geometry, both)));
  EXPECT_DOUBLE_EQ(both[0], r);
  lateral(xi + 1, xj + 1, xi + 2, tilt0, tilt1, geometry, &expected);
  EXPECT_DOUBLE_EQ(both[1], expected);
  const std::unique_ptr<ceres::CostFunction> cost(AccelerometersOnStates::Create(forward, lateral));
  testing::ExpectJacobiansMatchNumeric(*cost, {{xi, xi + 4},
                                               {xj, xj + 4},
                                               {tilt0, tilt0 + 2},
                                               {tilt1, tilt1 + 2},
                                               {geometry, geometry + 3}});
}

}  // namespace
}  // namespace nav::solvers
