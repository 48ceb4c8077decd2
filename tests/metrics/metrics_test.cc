// Metrics on constructed cases whose answers are known.
#include "nav/metrics/metrics.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/units.h"

namespace nav::metrics {
namespace {

struct Course {
  std::vector<double> t, course, speed;
};

// A GPS course turning slowly through +-pi, 10 m/s, with a stretch at 1 m/s (below threshold).
Course MakeCourse() {
  Course c;
  for (int k = 0; k < 300; ++k) {
    c.t.push_back(k + 0.5);
    c.course.push_back(WrapAngle(0.03 * k - 2.0));
    c.speed.push_back(k >= 100 && k < 120 ? 1.0 : 10.0);
  }
  return c;
}

TEST(HeadingMetricsTest, AConstantOffsetIsRemovedExactly) {
  // GIVEN an estimate = course + 25 degrees everywhere (and garbage where the car is slow)
  const Course c = MakeCourse();
  std::vector<double> t, yaw;
  for (int k = 0; k < 3000; ++k) {
    t.push_back(0.1 * k);
    const double truth = 0.03 * (t.back() - 0.5) - 2.0;
    const bool slow = t.back() > 101.0 && t.back() < 119.0;
    yaw.push_back(truth + 25.0 * kDegToRad + (slow ? 1.0 : 0.0));
  }
  const HeadingMetrics m = HeadingAgainstCourse(t, yaw, c.t, c.course, c.speed, HeadingOptions{});
  // THEN the offset is 25 degrees, the residual zero, and slow intervals are not compared
  EXPECT_NEAR(m.offset_deg, 25.0, 1e-6);
  EXPECT_NEAR(m.rms_deg, 0.0, 1e-6);
  EXPECT_NEAR(m.p95_deg, 0.0, 1e-6);
  // The 10 -> 1 m/s steps are faster than a car brakes: the two fast intervals next to them are
  // left out as implausible.
  EXPECT_EQ(m.count, 278u);
  EXPECT_EQ(m.outliers, 2u);
}

TEST(HeadingMetricsTest, APositionOutlierRemovesTheTwoIntervalsAroundIt) {
  // GIVEN 10 m/s east with one fix displaced by 15 m north (multipath)
  std::vector<double> t, e, n;
  for (int k = 0; k < 20; ++k) {
    t.push_back(k);
    e.push_back(10.0 * k);
    n.push_back(k == 10 ? 15.0 : 0.0);
  }
  std::vector<double> mid, speed;
  for (int k = 1; k < 20; ++k) {
    mid.push_back(k - 0.5);
    speed.push_back(std::hypot(e[k] - e[k - 1], n[k] - n[k - 1]));
  }
  const std::vector<bool> ok = PlausibleGpsIntervals(mid, speed, 6.0);
  for (int k = 0; k < 19; ++k) EXPECT_EQ(ok[k], k < 8 || k > 11) << k;
}

TEST(HeadingMetricsTest, SinusoidalErrorHasRmsOfAmplitudeOverSqrt2) {
  const Course c = MakeCourse();
  std::vector<double> t, yaw;
  for (int k = 0; k <= 3000; ++k) {
    t.push_back(0.1 * k);
    const double truth = 0.03 * (t.back() - 0.5) - 2.0;
    yaw.push_back(truth - 10.0 * kDegToRad +
                  4.0 * kDegToRad * std::sin(2.0 * kPi * (t.back() - 0.5) / 20.0));
  }
  HeadingOptions options;
  options.min_speed_mps = 0.0;
  const HeadingMetrics m = HeadingAgainstCourse(t, yaw, c.t, c.course, c.speed, options);
  EXPECT_NEAR(m.offset_deg, -10.0, 0.05);
  EXPECT_NEAR(m.rms_deg, 4.0 / std::sqrt(2.0), 0.05);
  EXPECT_NEAR(m.p95_deg, 4.0 * std::sin(kPi / 2 * 0.95), 0.2);
}

TEST(SpeedMetricsTest, ConstantBiasIsTheRmse) {
  std::vector<double> t, v, rt, rv;
  for (int k = 0; k < 400; ++k) {
    t.push_back(0.25 * k);
    v.push_back(5.0 + 0.1 * t.back() + 0.5);
  }
  for (int k = 0; k < 101; ++k) {
    rt.push_back(k + 0.5);
    rv.push_back(5.0 + 0.1 * rt.back());
  }
  const SpeedMetrics m = SpeedAgainstReference(t, v, rt, rv);
  EXPECT_NEAR(m.rmse_mps, 0.5, 1e-9);
  EXPECT_NEAR(m.mean_error_mps, 0.5, 1e-9);
  EXPECT_EQ(m.count, 100u);  // the last reference time lies past the estimate
}

TEST(DriftMetricsTest, KnownLinearDriftAtEveryHorizon) {
  // GIVEN a reference driving east at 10 m/s for 400 s and an estimate drifting 0.1 m/s north
  std::vector<double> rt, re, rn, t, e, n;
  for (int k = 0; k <= 400; ++k) {
    rt.push_back(k);
    re.push_back(10.0 * k);
    rn.push_back(0.0);
  }
  for (int k = 0; k <= 4000; ++k) {
    t.push_back(0.1 * k);
    e.push_back(t.back() * 10.0);
    n.push_back(t.back() < 20.0 ? 0.0 : 0.1 * (t.back() - 20.0));
  }
  const DriftMetrics d = DriftAgainstReference(t, e, n, rt, re, rn, 20.0, DriftOptions{});
  ASSERT_EQ(d.error_m.size(), 5u);
  const double horizons[] = {10, 30, 60, 120, 300};
  for (int h = 0; h < 5; ++h) EXPECT_NEAR(d.error_m[h], 0.1 * horizons[h], 1e-9);
  EXPECT_NEAR(d.final_time_s, 380.0, 1e-9);
  EXPECT_NEAR(d.final_error_m, 38.0, 1e-9);
  EXPECT_NEAR(d.distance_m, 3800.0, 1e-9);
  EXPECT_NEAR(d.final_error_percent, 1.0, 1e-9);
  // A horizon past the end is NaN, not a made-up number.
  DriftOptions longer;
  longer.horizons_s = {1000.0};
  EXPECT_TRUE(std::isnan(DriftAgainstReference(t, e, n, rt, re, rn, 20.0, longer).error_m[0]));
}

TEST(OutageMetricsTest, EstimatorErrorGrowingLinearlyInsideTheGap) {
  // GIVEN GPS every second for 600 s and an estimator whose error grows 0.5 m/s from the gap start
  std::vector<double> rt, re, rn;
  for (int k = 0; k <= 600; ++k) {
    rt.push_back(k);
    re.push_back(3.0 * k);
    rn.push_back(-2.0 * k);
  }
  int calls = 0;
  OutageEstimator estimator = [&](const Outage& outage, const std::vector<double>& t_s) {
    ++calls;
    std::vector<Position2d> out;
    for (double t : t_s) {
      EXPECT_GE(t, outage.start_s);
      EXPECT_LT(t, outage.end_s);
      out.push_back({3.0 * t + 0.5 * (t - outage.start_s), -2.0 * t});
    }
    return out;
  };
  OutageOptions options;
  options.durations_s = {30.0, 60.0};
  const std::vector<OutageDurationMetrics> m = OutageErrors(rt, re, rn, estimator, options);
  ASSERT_EQ(m.size(), 2u);
  // Gap of 30 s: withheld fixes at start + 0..29 s: mean error 0.5 * 14.5, max 0.5 * 29.
  EXPECT_NEAR(m[0].mean_error_m, 7.25, 1e-9);
  EXPECT_NEAR(m[0].max_error_m, 14.5, 1e-9);
  EXPECT_NEAR(m[0].mean_final_error_m, 14.5, 1e-9);
  EXPECT_NEAR(m[1].max_error_m, 29.5, 1e-9);
  // Placements every 30 s from 30 s after the start to 30 s before the end.
  EXPECT_EQ(m[0].outages, 18u);
  EXPECT_EQ(m[1].outages, 17u);
  EXPECT_EQ(calls, 35);
}

TEST(MagQualityTest, CircleHasZeroVariationEllipseDoesNot) {
  std::vector<double> t, cx, cy, ex, ey, yaw, yaw_ellipse, gyro;
  for (int k = 0; k < 720; ++k) {
    const double u = 2.0 * kPi * k / 360.0;
    t.push_back(0.1 * k);
    cx.push_back(20e-6 * std::sin(u));
    cy.push_back(20e-6 * std::cos(u));
    ex.push_back(26e-6 * std::sin(u));
    ey.push_back(20e-6 * std::cos(u));
    yaw.push_back(MagneticYawEnu(cx.back(), cy.back()));
    yaw_ellipse.push_back(MagneticYawEnu(ex.back(), ey.back()));
    gyro.push_back(u + 0.3 + 0.001 * t.back());  // offset and a gyro bias drift
  }
  const MagQuality circle = MagnetometerQuality(cx, cy, t, yaw, gyro);
  const MagQuality ellipse = MagnetometerQuality(ex, ey, t, yaw_ellipse, gyro);
  EXPECT_NEAR(circle.cv, 0.0, 1e-9);
  EXPECT_NEAR(circle.heading_rms_deg, 0.0, 1e-6);  // offset and drift removed
  EXPECT_GT(ellipse.cv, 0.05);
  // atan2(1.3 sin u, cos u) - u peaks at atan(1.3) - 45 deg = 7.4 deg.
  EXPECT_GT(ellipse.heading_rms_deg, 3.0);
  EXPECT_LT(ellipse.heading_rms_deg, 7.5);
}

TEST(TruthMetricsTest, KnownErrors) {
  Truth truth;
  std::vector<double> t, yaw, v, e, n;
  for (int k = 0; k <= 100; ++k) {
    truth.t_s.push_back(k);
    truth.yaw_enu_rad.push_back(0.01 * k);
    truth.speed_mps.push_back(10.0);
    truth.east_m.push_back(10.0 * k);
    truth.north_m.push_back(0.0);
    t.push_back(k);
    yaw.push_back(0.01 * k + 0.2);
    v.push_back(10.3);
    e.push_back(10.0 * k + 3.0);
    n.push_back(4.0);
  }
  const TruthMetrics m = AgainstTruth(truth, t, yaw, v, e, n);
  EXPECT_NEAR(m.heading_offset_deg, 0.2 * kRadToDeg, 1e-9);
  EXPECT_NEAR(m.heading_rms_deg, 0.0, 1e-9);
  EXPECT_NEAR(m.speed_rmse_mps, 0.3, 1e-9);
  EXPECT_NEAR(m.position_rms_m, 5.0, 1e-9);
  EXPECT_NEAR(m.position_final_m, 5.0, 1e-9);
  const ConstantError x_c{"x_c", "m", 0.30, 0.35};
  EXPECT_NEAR(x_c.error(), -0.05, 1e-12);
}

TEST(TumWriterTest, WritesPosesWithYawQuaternions) {
  const std::string dir = testing::ScratchDir("TumWriterTest");
  const std::string path = dir + "/track.tum";
  const TimeNs t0 = 1'678'937'272'000'000'000LL;
  WriteTum(path, t0, {0.0, 0.5, 1.0}, {1.0, kNaN, 3.0}, {2.0, 0.0, -4.0}, {kPi / 2, 0.0, 0.0});
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line[0], '#');
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 2u);  // the NaN row is left out
  std::istringstream first(rows[0]);
  std::string stamp;
  double x, y, z, qx, qy, qz, qw;
  first >> stamp >> x >> y >> z >> qx >> qy >> qz >> qw;
  EXPECT_EQ(stamp, "1678937272.000000000");
  EXPECT_DOUBLE_EQ(x, 1.0);
  EXPECT_DOUBLE_EQ(y, 2.0);
  EXPECT_DOUBLE_EQ(z, 0.0);
  EXPECT_NEAR(qz, std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(qw, std::sqrt(0.5), 1e-9);
  EXPECT_EQ(rows[1].substr(0, 20), "1678937273.000000000");
  EXPECT_THROW(WriteTum(dir + "/no/such/dir/x.tum", t0, {0.0}, {0.0}, {0.0}, {0.0}), Error);
}

}  // namespace
}  // namespace nav::metrics
