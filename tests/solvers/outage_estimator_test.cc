// JointOutageEstimator (comparison.h): the GPS-outage metric's joint-smoother re-solves, grouped
// so that one Ceres solve answers every outage of a group, against one solve per outage.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nav/metrics/metrics.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/comparison.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

TEST(JointOutageEstimator, GroupedSolvesAgreeWithOneSolvePerOutage) {
  // GIVEN donuts and two laps of the solver tests' city drive (about 5 minutes)
  const testing::DonutsAndCity recorded = testing::SimulateDonutsAndCity(51, 3, 8.0, 2.5, 2);
  const OptimiseResult optimised =
      RunOptimisePipeline(recorded.donuts.drive, recorded.drive.drive, {});
  std::vector<double> t, east, north;
  for (const PlanarGpsFix& fix : optimised.gps) {
    t.push_back(fix.time_s);
    east.push_back(fix.enu_m.x());
    north.push_back(fix.enu_m.y());
  }
  metrics::OutageOptions options;
  options.durations_s = {30.0, 60.0};
  // WHEN evaluating outages with the grouped estimator and with one solve per outage
  OutageSolveLog log;
  std::vector<std::string> lines;
  log.line = [&lines](const std::string& line) { lines.push_back(line); };
  const auto grouped = metrics::OutageErrors(
      t, east, north, JointOutageEstimator(optimised, options, t.front(), &log), options);
  std::size_t single_solves = 0;
  const auto single = metrics::OutageErrors(
      t, east, north,
      [&](const metrics::Outage& outage, const std::vector<double>& times) {
        JointSmootherOptions o = optimised.joint_options;
        o.gps_mode = GpsMode::kOutages;
        o.outages = {{outage.start_s, outage.end_s}};
        o.compute_covariance = false;
        const JointSmootherResult joint = SmoothDrive(optimised.JointInput(), o);
        ++single_solves;
        std::vector<metrics::Position2d> out;
        for (double time : times) {
          const Eigen::Vector2d p = joint.GpsReadingAt(time);  // as the metric: against GPS
          out.push_back({p.x(), p.y()});
        }
        return out;
      },
      options);
  // THEN every placement is evaluated, with ceil((d + 60) / spacing) solves per duration at most,
  // and the errors agree with the per-outage solves within a fraction of a metre
  ASSERT_EQ(grouped.size(), 2u);
  ASSERT_EQ(single.size(), 2u);
  std::size_t most = 0;
  for (std::size_t i = 0; i < grouped.size(); ++i) {
    EXPECT_EQ(grouped[i].outages, single[i].outages);
    EXPECT_GT(grouped[i].outages, 4u);
    EXPECT_NEAR(grouped[i].mean_error_m, single[i].mean_error_m, 0.15)
        << grouped[i].duration_s << " s outages";
    EXPECT_LT(grouped[i].mean_error_m, 5.0);
    most += static_cast<std::size_t>(std::ceil((grouped[i].duration_s + 60.0) / options.spacing_s));
  }
  EXPECT_LE(log.solves, most);
  EXPECT_LT(log.solves, single_solves);
  EXPECT_EQ(lines.size(), log.solves);
}

}  // namespace
}  // namespace nav::solvers
