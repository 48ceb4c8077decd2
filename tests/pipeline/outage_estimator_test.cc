// JointOutageEstimator (comparison.h): the GPS-outage metric's joint-smoother re-solves, grouped
// so that one Ceres solve answers every outage of a group, against one solve per outage; its
// reduced problems (solvers::JointSmootherOptions::free_windows) against the full re-solves.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/metrics/metrics.h"
#include "nav/pipeline/comparison.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "solvers/test_helpers.h"

namespace nav::pipeline {
namespace {

// Donuts and two laps of the solver tests' city drive (about 5 minutes), optimised; once per
// process.
const OptimiseResult& OptimisedCity() {
  static const OptimiseResult optimised = [] {
    const solvers::testing::DonutsAndCity recorded =
        solvers::testing::SimulateDonutsAndCity(51, 3, 8.0, 2.5, 2);
    return RunOptimisePipeline(recorded.donuts.drive, recorded.drive.drive, {});
  }();
  return optimised;
}

struct FixSeries {
  std::vector<double> t, east, north;
};

FixSeries GpsOf(const OptimiseResult& optimised) {
  FixSeries f;
  for (const solvers::PlanarGpsFix& fix : optimised.gps) {
    f.t.push_back(fix.time_s);
    f.east.push_back(fix.enu_m.x());
    f.north.push_back(fix.enu_m.y());
  }
  return f;
}

TEST(JointOutageEstimator, GroupedSolvesAgreeWithOneSolvePerOutage) {
  // GIVEN donuts and two laps of the solver tests' city drive (about 5 minutes)
  const OptimiseResult& optimised = OptimisedCity();
  const FixSeries gps = GpsOf(optimised);
  const std::vector<double>&t = gps.t, &east = gps.east, &north = gps.north;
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
        solvers::JointSmootherOptions o = optimised.joint_options;
        o.gps_mode = solvers::GpsMode::kOutages;
        o.outages = {{outage.start_s, outage.end_s}};
        o.compute_covariance = false;
        const solvers::JointSmootherResult joint = solvers::SmoothDrive(optimised.JointInput(), o);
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

TEST(JointOutageEstimator, ReducedProblemsAgreeWithTheFullReSolves) {
  // GIVEN the optimised city drive
  const OptimiseResult& optimised = OptimisedCity();
  const FixSeries gps = GpsOf(optimised);
  metrics::OutageOptions options;
  options.durations_s = {30.0, 60.0, 120.0};
  // WHEN the outages are re-solved as reduced problems (the default margin) and as full ones
  const auto errors = [&](double margin_s) {
    return metrics::OutageErrors(
        gps.t, gps.east, gps.north,
        JointOutageEstimator(optimised, options, gps.t.front(), nullptr, margin_s), options);
  };
  const auto reduced = errors(kOutageFreeMarginS);
  const auto full = errors(std::numeric_limits<double>::infinity());
  // THEN each duration's mean and maximum error agree within 5 % (+ 5 cm): far below the spread
  // of the errors between placements (the metric's own noise)
  ASSERT_EQ(reduced.size(), 3u);
  ASSERT_EQ(full.size(), 3u);
  for (std::size_t i = 0; i < reduced.size(); ++i) {
    EXPECT_EQ(reduced[i].outages, full[i].outages);
    EXPECT_NEAR(reduced[i].mean_error_m, full[i].mean_error_m, 0.05 + 0.05 * full[i].mean_error_m)
        << full[i].duration_s << " s outages";
    EXPECT_NEAR(reduced[i].max_error_m, full[i].max_error_m, 0.05 + 0.05 * full[i].max_error_m)
        << full[i].duration_s << " s outages";
  }
}

TEST(JointSmootherFreeWindows, OnlyTheWindowsMoveAndAWarmStartIsNeeded) {
  // GIVEN the optimised city drive and a reduced problem with the GPS withheld in 100-160 s, free
  // from 80 s to 180 s
  const OptimiseResult& optimised = OptimisedCity();
  solvers::JointSmootherOptions options = optimised.joint_options;
  options.compute_covariance = false;
  options.gps_mode = solvers::GpsMode::kOutages;
  options.outages = {{100.0, 160.0}};
  options.free_windows = {{80.0, 180.0}};
  // WHEN solved from the all-GPS solve
  const solvers::JointSmootherResult reduced =
      solvers::SmoothDrive(optimised.JointInput(), options, optimised.joint);
  // THEN the keyframes outside the window keep the all-GPS solve's values exactly, the globals
  // too, and the window's move
  const solvers::JointSmootherResult& all = optimised.joint;
  ASSERT_EQ(reduced.keyframe_time_s, all.keyframe_time_s);
  double moved_m = 0.0;
  for (std::size_t i = 0; i < all.keyframe_time_s.size(); ++i) {
    const double t = all.keyframe_time_s[i];
    const double change = (reduced.position_enu_m[i] - all.position_enu_m[i]).norm();
    if (t < 80.0 || t > 180.0) {
      ASSERT_EQ(change, 0.0) << "keyframe at " << t << " s";
      ASSERT_EQ(reduced.speed_mps[i], all.speed_mps[i]) << "keyframe at " << t << " s";
    } else {
      moved_m = std::max(moved_m, change);
    }
  }
  EXPECT_GT(moved_m, 0.01);
  EXPECT_EQ(reduced.lever_arm_m, all.lever_arm_m);
  EXPECT_NEAR(reduced.heading_offset_rad, all.heading_offset_rad, 1e-12);
  EXPECT_THROW(solvers::SmoothDrive(optimised.JointInput(), options), Error);
}

}  // namespace
}  // namespace nav::pipeline
