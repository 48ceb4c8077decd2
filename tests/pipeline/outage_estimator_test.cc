// JointOutageEstimator (outage_estimator.h): the GPS-outage metric's joint-smoother re-solves,
// grouped so that one Ceres solve answers every outage of a group, against one solve per outage;
// its reduced problems (solvers::JointSmootherOptions::solve.free_windows) against the full
// re-solves.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/metrics/metrics.h"
#include "nav/pipeline/outage_estimator.h"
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
        o.solve.gps_mode = solvers::GpsMode::kOutages;
        o.solve.outages = {{outage.start_s, outage.end_s}};
        o.covariance.compute = false;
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

// The optimised city drive as it would have come out had the fixes inside `window` read
// shift_east_m further east: those fixes moved and the all-GPS joint solve re-done on them (same
// options, warm-started from the original), everything else as optimised.
OptimiseResult WithFixesMoved(const OptimiseResult& optimised, const metrics::Outage& window,
                              double shift_east_m) {
  OptimiseResult moved = optimised;
  for (solvers::PlanarGpsFix& fix : moved.gps) {
    if (fix.time_s >= window.start_s && fix.time_s <= window.end_s) fix.enu_m.x() += shift_east_m;
  }
  solvers::JointSmootherOptions options = moved.joint_options;
  options.covariance.compute = false;
  moved.joint = solvers::SmoothDrive(moved.JointInput(), options, optimised.joint);
  return moved;
}

// The largest distance between two estimates of the same outage at the fixes inside it [m].
double LargestDifference(const std::vector<metrics::Position2d>& a,
                         const std::vector<metrics::Position2d>& b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    largest = std::max(largest, std::hypot(a[i].east_m - b[i].east_m, a[i].north_m - b[i].north_m));
  }
  return largest;
}

TEST(JointOutageEstimator, WithheldFixesDoNotReachTheirWindow) {
  // GIVEN the optimised city drive, and the same drive with the fixes inside one 60 s outage
  // window moved 8 m east (its all-GPS solve follows them)
  const OptimiseResult& optimised = OptimisedCity();
  const FixSeries gps = GpsOf(optimised);
  metrics::OutageOptions options;
  options.durations_s = {60.0};
  const metrics::Outage window{gps.t.front() + options.margin_s + 4 * options.spacing_s,
                               gps.t.front() + options.margin_s + 4 * options.spacing_s + 60.0};
  const OptimiseResult moved = WithFixesMoved(optimised, window, 8.0);
  std::vector<double> inside;
  for (double t : gps.t) {
    if (t >= window.start_s && t <= window.end_s) inside.push_back(t);
  }
  ASSERT_GT(inside.size(), 50u);
  double all_gps_moved_m = 0.0;
  for (double t : inside) {
    all_gps_moved_m = std::max(
        all_gps_moved_m, (moved.joint.GpsReadingAt(t) - optimised.joint.GpsReadingAt(t)).norm());
  }
  ASSERT_GT(all_gps_moved_m, 4.0) << "the all-GPS solve follows the moved fixes";
  // WHEN the window is estimated with its fixes withheld, on both drives
  const auto estimate = [&](const OptimiseResult& o, const OutageSolveSettings& settings) {
    return JointOutageEstimator(o, options, gps.t.front(), nullptr, settings)(window, inside);
  };
  OutageSolveSettings whole;  // the default: the whole problem free in each grouped solve
  whole.threads = 2;
  OutageSolveSettings reduced = whole;
  reduced.free_margin_s = kOutageFreeMarginS;
  const double whole_change_m =
      LargestDifference(estimate(optimised, whole), estimate(moved, whole));
  const double reduced_change_m =
      LargestDifference(estimate(optimised, reduced), estimate(moved, reduced));
  // THEN the default estimate does not see where the withheld fixes were (it differs by what the
  // two warm starts leave within Ceres' tolerance), while the reduced problem, held at the
  // all-GPS solve outside the window's margins, is pulled towards them: the leak this check
  // catches
  EXPECT_LT(whole_change_m, 0.01) << "the withheld fixes leak into the default estimate";
  EXPECT_GT(reduced_change_m, 0.2) << "the check cannot see the reduced problem's leak";
  std::cout << "largest change inside the window, whole problem " << whole_change_m
            << " m, reduced " << reduced_change_m << " m, all-GPS solve " << all_gps_moved_m
            << " m\n";
}

TEST(JointOutageEstimator, ThreadsDoNotChangeTheAnswers) {
  // GIVEN the optimised city drive
  const OptimiseResult& optimised = OptimisedCity();
  const FixSeries gps = GpsOf(optimised);
  metrics::OutageOptions options;
  options.durations_s = {30.0};
  // WHEN the grouped solves run one at a time and two at a time
  const auto errors = [&](int threads) {
    OutageSolveSettings settings;
    settings.threads = threads;
    OutageSolveLog log;
    const auto out = metrics::OutageErrors(
        gps.t, gps.east, gps.north,
        JointOutageEstimator(optimised, options, gps.t.front(), &log, settings), options);
    EXPECT_EQ(log.solves, 3u);  // ceil((30 + 60) / 30) groups
    return out;
  };
  const auto one = errors(1);
  const auto two = errors(2);
  // THEN the figures are the same to the bit
  ASSERT_EQ(one.size(), 1u);
  ASSERT_EQ(two.size(), 1u);
  EXPECT_EQ(one[0].outages, two[0].outages);
  EXPECT_EQ(one[0].mean_error_m, two[0].mean_error_m);
  EXPECT_EQ(one[0].max_error_m, two[0].max_error_m);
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
  options.covariance.compute = false;
  options.solve.gps_mode = solvers::GpsMode::kOutages;
  options.solve.outages = {{100.0, 160.0}};
  options.solve.free_windows = {{80.0, 180.0}};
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
  EXPECT_EQ(reduced.Global(solvers::JointGlobal::kLeverArm),
            all.Global(solvers::JointGlobal::kLeverArm));
  EXPECT_NEAR(reduced.Global(solvers::JointGlobal::kHeadingOffset),
              all.Global(solvers::JointGlobal::kHeadingOffset), 1e-12);
  EXPECT_THROW(solvers::SmoothDrive(optimised.JointInput(), options), Error);
}

}  // namespace
}  // namespace nav::pipeline
