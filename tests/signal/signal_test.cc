#include "nav/signal/signal.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/drive.h"
#include "nav/core/units.h"

namespace nav::signal {
namespace {

TEST(UnwrapTest, RemovesTwoPiJumpsAndKeepsNaN) {
  // GIVEN a yaw turning steadily through +-pi, with a NaN in the middle
  std::vector<double> truth, wrapped;
  for (int k = 0; k < 100; ++k) {
    truth.push_back(2.5 + 0.1 * k);
    wrapped.push_back(std::remainder(truth.back(), 2.0 * kPi));
  }
  wrapped[50] = kNaN;
  // WHEN unwrapped
  const std::vector<double> out = Unwrap(wrapped);
  // THEN the continuous series comes back (up to the first sample's branch)
  for (int k = 0; k < 100; ++k) {
    if (k == 50) {
      EXPECT_TRUE(std::isnan(out[k]));
      continue;
    }
    EXPECT_NEAR(out[k], truth[k], 1e-9) << "k=" << k;
  }
}

TEST(CumulativeTrapezoidTest, ExactForLinearFunctions) {
  const std::vector<double> t = {0.0, 0.5, 1.5, 3.0};
  std::vector<double> y;
  for (double ti : t) y.push_back(2.0 * ti + 1.0);
  const std::vector<double> out = CumulativeTrapezoid(t, y, 4.0);
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(out[k], 4.0 + t[k] * t[k] + t[k], 1e-12);
}

TEST(GradientTest, ExactForQuadraticsOnUnevenSpacing) {
  const std::vector<double> t = {0.0, 0.3, 1.0, 1.2, 2.0};
  std::vector<double> y;
  for (double ti : t) y.push_back(ti * ti);
  const std::vector<double> out = Gradient(t, y);
  for (std::size_t k = 1; k + 1 < t.size(); ++k) EXPECT_NEAR(out[k], 2.0 * t[k], 1e-12);
}

TEST(InterpolateTest, LinearInsideNaNOutside) {
  const std::vector<double> t = {0.0, 1.0, 2.0};
  const std::vector<double> y = {0.0, 10.0, 0.0};
  const std::vector<double> out = InterpolateAt(t, y, {-0.1, 0.25, 1.0, 1.5, 2.0, 2.1});
  EXPECT_TRUE(std::isnan(out[0]));
  EXPECT_DOUBLE_EQ(out[1], 2.5);
  EXPECT_DOUBLE_EQ(out[2], 10.0);
  EXPECT_DOUBLE_EQ(out[3], 5.0);
  EXPECT_DOUBLE_EQ(out[4], 0.0);
  EXPECT_TRUE(std::isnan(out[5]));
  EXPECT_DOUBLE_EQ(InterpolateOne(t, y, 1.5), 5.0);
  EXPECT_TRUE(std::isnan(InterpolateOne(t, y, 3.0)));
}

TEST(FirstOrderFilterTest, LowAndHighPassAreComplementary) {
  // LP_tau(x) + HP_tau(x) = x exactly for the same tau: the complementary filter relies on it.
  std::vector<double> t, x;
  for (int k = 0; k < 500; ++k) {
    t.push_back(0.025 * k + 0.001 * (k % 3));
    x.push_back(std::sin(0.3 * k) + 0.01 * k);
  }
  const std::vector<double> lp = LowPassFirstOrder(t, x, 2.0);
  const std::vector<double> hp = HighPassFirstOrder(t, x, 2.0);
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(lp[k] + hp[k], x[k], 1e-12);
}

TEST(FirstOrderFilterTest, LowPassStepResponseHasTheTimeConstant) {
  std::vector<double> t, x;
  for (int k = 0; k <= 10000; ++k) {
    t.push_back(0.001 * k);
    x.push_back(k == 0 ? 0.0 : 1.0);
  }
  const std::vector<double> lp = LowPassFirstOrder(t, x, 1.0);
  EXPECT_NEAR(lp[1000], 1.0 - std::exp(-1.0), 1e-3);  // 63 % after one tau
  EXPECT_NEAR(TimeConstantFromCutoff(1.0 / (2.0 * kPi)), 1.0, 1e-12);
}

TEST(MovingStdDevTest, ConstantIsZeroAlternatingIsOne) {
  std::vector<double> constant(50, 3.0), alternating;
  for (int k = 0; k < 50; ++k) alternating.push_back(k % 2 ? 1.0 : -1.0);
  const std::vector<double> a = MovingStdDev(constant, 5);
  const std::vector<double> b = MovingStdDev(alternating, 5);
  for (int k = 0; k < 50; ++k) EXPECT_NEAR(a[k], 0.0, 1e-12);
  EXPECT_NEAR(b[25], std::sqrt(1.0 - 1.0 / 121.0), 1e-12);  // 11 samples: mean 1/11
}

TEST(RunsTest, KeepsOnlyRunsLongEnough) {
  std::vector<double> t;
  for (int k = 0; k < 20; ++k) t.push_back(k);
  std::vector<bool> flags(20, false);
  for (int k = 2; k < 5; ++k) flags[k] = true;    // lasts 2 s
  for (int k = 10; k < 20; ++k) flags[k] = true;  // lasts 9 s, to the end
  const std::vector<Interval> runs = RunsLongerThan(t, flags, 5.0);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].begin, 10u);
  EXPECT_EQ(runs[0].end, 20u);
}

TEST(StatisticsTest, MatchNumpyDefinitions) {
  const std::vector<double> v = {4.0, 1.0, kNaN, 3.0, 2.0};
  EXPECT_DOUBLE_EQ(Mean(v), 2.5);
  EXPECT_DOUBLE_EQ(Percentile(v, 50.0), 2.5);
  EXPECT_NEAR(Percentile(v, 95.0), 3.85, 1e-12);  // numpy.percentile([1,2,3,4], 95)
  EXPECT_DOUBLE_EQ(Rms({3.0, -4.0}), std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(StdDev({1.0, 3.0}), 1.0);
  EXPECT_EQ(CountFinite(v), 4u);
  EXPECT_TRUE(std::isnan(Mean({kNaN})));
  EXPECT_DOUBLE_EQ(MedianInterval({0.0, 1.0, 3.0, 4.0}), 1.0);
}

// 1.4826 times the median absolute residual: about zero, and about the values' median; NaN and
// infinite values left out, NaN when nothing is left.
TEST(RobustSigma, MedianAbsoluteDeviationScaledToANormalSigma) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(RobustSigmaAboutZero({1.0, -1.0, 2.0, -2.0, nan}), 1.4826 * 1.5);
  EXPECT_DOUBLE_EQ(RobustSigmaAboutZero({-3.0, 0.5, 100.0}), 1.4826 * 3.0);  // one outlier
  EXPECT_DOUBLE_EQ(RobustSigmaAboutMedian({10.0, 11.0, 12.0, 13.0, 1e9, nan}), 1.4826);
  EXPECT_DOUBLE_EQ(RobustSigmaAboutMedian({10.0, 11.0, 13.0, 16.0}), 1.4826 * 1.5);
  EXPECT_TRUE(std::isnan(RobustSigmaAboutZero({})));
  EXPECT_TRUE(std::isnan(RobustSigmaAboutMedian({nan})));
}

}  // namespace
}  // namespace nav::signal
