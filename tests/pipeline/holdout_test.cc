// The held-out GPS-free evaluation (EvaluateHoldout): its rows on a simulated drive, the split's
// checks, and that the closed form learns from no GPS after the split; and navigating a second
// drive of one car GPS-free with the constants the first drive learned (LearnedConstants).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nav/closed_form/pipeline.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/pipeline/comparison.h"
#include "solvers/test_helpers.h"

namespace nav::pipeline {
namespace {

using solvers::testing::AxisRms;
using solvers::testing::HeadingRmsDeg;
using solvers::testing::TruthAtKeyframes;

struct HoldoutCase {
  solvers::testing::DonutsAndCity sim;
  closed_form::ClosedFormResult closed;
  OptimiseResult optimised;
};

const HoldoutCase& City() {
  static const HoldoutCase c = [] {
    HoldoutCase out;
    out.sim = solvers::testing::SimulateDonutsAndCity(171, 4, 12.0, 4.0, 2);
    closed_form::ClosedFormPipeline(closed_form::ClosedFormOptions())
        .Run(&out.sim.donuts.drive, out.sim.drive.drive, &out.closed);
    out.optimised = RunOptimisePipeline(out.sim.donuts.drive, out.sim.drive.drive, {});
    return out;
  }();
  return c;
}

TEST(HoldoutSplit, OnlyFractionsStrictlyInsideTheDriveAreAccepted) {
  for (double bad : {0.0, 1.0, -0.2, 1.5, std::nan("")}) {
    try {
      CheckHoldoutSplit(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("strictly between 0 and 1"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("--holdout-split"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(CheckHoldoutSplit(0.25));
  EXPECT_DOUBLE_EQ(HoldoutSplitTime({2.0, 5.0, 12.0}, 0.25), 4.5);
  EXPECT_THROW(HoldoutSplitTime({0.0, 1.0}, 1.0), Error);
}

TEST(HoldoutSplit, DriveWithGpsBeforeKeepsTheImuAndTheEarlierFixes) {
  const Drive& drive = City().sim.drive.drive;
  const double split_s = 100.0;
  const Drive before = DriveWithGpsBefore(drive, split_s);
  EXPECT_EQ(before.imu.size(), drive.imu.size());
  const TimeNs t0 = drive.imu.samples.front().time_ns;
  std::size_t expected = 0;
  for (const GpsFix& f : drive.gps.fixes) expected += NanosToSeconds(f.time_ns - t0) < split_s;
  ASSERT_GT(expected, 10u);
  ASSERT_LT(expected, drive.gps.size());
  EXPECT_EQ(before.gps.size(), expected);
  EXPECT_LT(NanosToSeconds(before.gps.fixes.back().time_ns - t0), split_s);
}

TEST(Holdout, RowsExistWithFiniteValuesAndTheChainDriftsLessThanTheClosedForm) {
  const HoldoutCase& c = City();
  const double split_s = HoldoutSplitTime(c.closed.imu.t_s, 0.5);
  const closed_form::ClosedFormResult learning =
      HoldoutClosedForm(closed_form::ClosedFormPipeline(closed_form::ClosedFormOptions()),
                        &c.sim.donuts.drive, c.sim.drive.drive, split_s);
  const HoldoutResult h = EvaluateHoldout(c.closed, learning, c.optimised, split_s, {});
  for (const char* metric :
       {"heading_rms", "speed_rmse", "position_rms", "error_at_10s", "error_at_30s", "error_at_60s",
        "error_at_120s", "final_error", "final_error_percent"}) {
    const ComparisonRow* row = h.table.Find("holdout", metric);
    ASSERT_NE(row, nullptr) << metric;
    EXPECT_TRUE(std::isfinite(row->closed_form)) << metric;
    EXPECT_TRUE(std::isfinite(row->optimised)) << metric;
  }
  EXPECT_DOUBLE_EQ(h.table.Find("holdout", "split")->optimised, split_s);
  // The held-out solve saw no GPS after the split: it drifts (error grows from 10 s to the
  // end), yet its gyro + magnetometer heading and the learned constants keep it within tens of
  // metres; the closed form, aligned once on the learning part, drifts further.
  const ComparisonRow& at10 = *h.table.Find("holdout", "error_at_10s");
  const ComparisonRow& final = *h.table.Find("holdout", "final_error");
  EXPECT_LT(at10.optimised, final.optimised);
  EXPECT_LT(at10.optimised, 5.0);
  EXPECT_LT(h.table.Find("holdout", "position_rms")->optimised,
            h.table.Find("holdout", "position_rms")->closed_form);
  // Against the GPS course (noisy: the all-GPS solve itself is several degrees off it here) the
  // held-out heading beats the closed form's over the same part.
  EXPECT_LT(h.table.Find("holdout", "heading_rms")->optimised,
            h.table.Find("holdout", "heading_rms")->closed_form);
  // Every fix after the split withheld (the all-GPS solve may leave one fix at the drive's end
  // out: past its last keyframe).
  EXPECT_LT(h.joint.gps_factors, c.optimised.joint.gps_factors);
  EXPECT_GE(h.joint.gps_factors + h.optimised.t_s.size(), c.optimised.joint.gps_factors);
  EXPECT_LE(h.joint.gps_factors + h.optimised.t_s.size(), c.optimised.joint.gps_factors + 1);
  // Each track's error is the distance to its own fix.
  ASSERT_FALSE(h.optimised.t_s.empty());
  const std::size_t i = h.optimised.t_s.size() / 2;
  EXPECT_NEAR(h.optimised.error_m[i],
              std::hypot(h.optimised.east_m[i] - h.optimised.gps_east_m[i],
                         h.optimised.north_m[i] - h.optimised.gps_north_m[i]),
              1e-9);
}

// The closed form's held-out rows use no GPS after the split: with every later fix moved 300 m
// north (and 0.002 deg of longitude east), they are the same to the last digit when judged
// against the true fixes.
TEST(Holdout, ClosedFormRowsIgnoreTheGpsAfterTheSplit) {
  const HoldoutCase& c = City();
  const double split_s = HoldoutSplitTime(c.closed.imu.t_s, 0.5);
  Drive corrupted = c.sim.drive.drive;
  const TimeNs t0 = corrupted.imu.samples.front().time_ns;
  std::size_t moved = 0;
  for (GpsFix& f : corrupted.gps.fixes) {
    if (NanosToSeconds(f.time_ns - t0) < split_s) continue;
    f.latitude_deg += 300.0 / 111e3;
    f.longitude_deg += 0.002;
    ++moved;
  }
  ASSERT_GT(moved, 50u);
  const closed_form::ClosedFormPipeline pipeline{closed_form::ClosedFormOptions()};
  const auto clean = HoldoutClosedForm(pipeline, &c.sim.donuts.drive, c.sim.drive.drive, split_s);
  const auto dirty = HoldoutClosedForm(pipeline, &c.sim.donuts.drive, corrupted, split_s);
  const HoldoutResult a = EvaluateHoldout(c.closed, clean, c.optimised, split_s, {});
  const HoldoutResult b = EvaluateHoldout(c.closed, dirty, c.optimised, split_s, {});
  ASSERT_EQ(a.table.rows.size(), b.table.rows.size());
  std::size_t finite = 0;
  for (std::size_t r = 0; r < a.table.rows.size(); ++r) {
    const double x = a.table.rows[r].closed_form, y = b.table.rows[r].closed_form;
    if (!std::isfinite(x)) continue;
    ++finite;
    EXPECT_EQ(x, y) << a.table.rows[r].metric;
  }
  EXPECT_GE(finite, 9u);
  // The corruption does reach the closed form when it is given all the GPS: its stops (from the
  // GPS speed) or alignment see the moved fixes, so the check above is not vacuous.
  closed_form::ClosedFormResult all_dirty;
  pipeline.Run(&c.sim.donuts.drive, corrupted, &all_dirty);
  const HoldoutResult leaked = EvaluateHoldout(c.closed, all_dirty, c.optimised, split_s, {});
  EXPECT_NE(leaked.table.Find("holdout", "speed_rmse")->closed_form,
            a.table.Find("holdout", "speed_rmse")->closed_form);
}

// Errors of a GPS-free chain against the simulator's truth: the heading's constant error (its
// circular mean: what the heading offset and the mounting yaw decide) and its RMS about that
// constant, and the per-axis RMS of the position relative to the start (a GPS-free solve starts
// at 0).
struct GpsFreeErrors {
  double heading_offset_deg = kNaN;
  double heading_rms_deg = kNaN;
  double position_rms_m = kNaN;
};
GpsFreeErrors ErrorsAgainstTruth(const sim::SimulatedDrive& sim, const OptimiseResult& r) {
  GpsFreeErrors e;
  auto yaw = [&](std::size_t k) { return k < r.t_s.size() ? r.joint.YawAt(r.t_s[k]) : NAN; };
  e.heading_rms_deg = HeadingRmsDeg(sim, yaw);
  double s = 0.0, c = 0.0;
  for (std::size_t k = 0; k < sim.truth.samples.size() && k < r.t_s.size(); ++k) {
    const double err = WrapAngle(yaw(k) - sim.truth.samples[k].yaw_enu_rad);
    if (std::isfinite(err)) s += std::sin(err), c += std::cos(err);
  }
  e.heading_offset_deg = std::atan2(s, c) * 180.0 / M_PI;
  const auto& samples = sim.truth.samples;
  std::vector<Eigen::Vector2d> errors;
  for (std::size_t i = 0; i < r.joint.keyframe_time_s.size(); ++i) {
    const auto k = std::min<std::size_t>(
        samples.size() - 1,
        static_cast<std::size_t>(std::lround(r.joint.keyframe_time_s[i] / r.imu_dt_s)));
    const Eigen::Vector2d truth =
        (samples[k].position_enu_m - samples.front().position_enu_m).head<2>();
    errors.push_back(r.joint.position_enu_m[i] - r.joint.position_enu_m.front() - truth);
  }
  e.position_rms_m = AxisRms(errors);
  return e;
}

// Calibrate on drive A (circles + a city drive with GPS), navigate drive B of the same car (its
// own route and seed: other turn-on biases and noise) with no GPS at all: with A's calibration
// and learned constants B's heading and position beat B calibrated from nothing (its own
// samples fitted as circles, the default heading offset).
TEST(CalibrationTransfer, SecondDriveGpsFreeBeatsCalibratingFromNothing) {
  const HoldoutCase& a = City();
  sim::SimulationConfig config;
  config.seed = 175;
  const std::string route =
      "yaw_deg 0\nspeed 11\nstraight 250\nturn right 18 90\nstraight 350\nstop 6\n"
      "turn left 15 90\nstraight 300\nroundabout 12 270\nstraight 200\nturn left 20 90\n"
      "straight 400\nstop 5\nlaps 2\n";
  const sim::SimulatedDrive b = sim::Simulate(config, sim::ParseRouteText(route, "town", 12.0));
  Drive b_without_gps = b.drive;
  b_without_gps.gps.fixes.clear();
  b_without_gps.gps.raw_sentences.clear();
  OptimiseSettings gps_free;
  gps_free.gps_mode = "none";
  const OptimiseResult nothing = RunOptimisePipeline(b_without_gps, gps_free);
  OptimiseSettings with_a = gps_free;
  with_a.given_constants = LearnedConstantsOf(a.optimised.joint, a.optimised.joint_options);
  const OptimiseResult transferred =
      RunOptimisePipeline(a.optimised.mag.calibration, b_without_gps, with_a);
  EXPECT_EQ(transferred.joint.gps_factors, 0u);
  // Held at A's values: the joint smoother estimates no global without GPS.
  EXPECT_DOUBLE_EQ(transferred.joint.heading_offset_rad, a.optimised.joint.heading_offset_rad);
  EXPECT_DOUBLE_EQ(transferred.joint.lever_arm_m, a.optimised.joint.lever_arm_m);
  const GpsFreeErrors e_nothing = ErrorsAgainstTruth(b, nothing);
  const GpsFreeErrors e_a = ErrorsAgainstTruth(b, transferred);
  RecordProperty("heading_offset_deg_from_nothing", std::to_string(e_nothing.heading_offset_deg));
  RecordProperty("heading_offset_deg_with_a", std::to_string(e_a.heading_offset_deg));
  RecordProperty("heading_rms_deg_from_nothing", std::to_string(e_nothing.heading_rms_deg));
  RecordProperty("heading_rms_deg_with_a", std::to_string(e_a.heading_rms_deg));
  RecordProperty("position_rms_m_from_nothing", std::to_string(e_nothing.position_rms_m));
  RecordProperty("position_rms_m_with_a", std::to_string(e_a.position_rms_m));
  std::cout << "GPS-free drive B: heading offset " << e_nothing.heading_offset_deg << " -> "
            << e_a.heading_offset_deg << " deg, heading RMS " << e_nothing.heading_rms_deg << " -> "
            << e_a.heading_rms_deg << " deg, position RMS " << e_nothing.position_rms_m << " -> "
            << e_a.position_rms_m << " m (from nothing -> with drive A's calibration)\n";
  // What the car's constants carry: the absolute heading (heading offset with the mounting yaw),
  // within 0.5 deg with A's against the default offset's error; the heading's shape (about its
  // constant) stays within 10 % of B's own calibration (B's drive-fit calibration, refined in the
  // joint smoother, is as good as A's circles on the simulator); the position, dominated by
  // B's own turn-on accelerometer bias without GPS, no worse.
  EXPECT_LT(std::fabs(e_a.heading_offset_deg), 0.5);
  EXPECT_LT(std::fabs(e_a.heading_offset_deg), std::fabs(e_nothing.heading_offset_deg));
  EXPECT_LT(e_a.heading_rms_deg, 1.1 * e_nothing.heading_rms_deg);
  EXPECT_LE(e_a.position_rms_m, e_nothing.position_rms_m);
}

}  // namespace
}  // namespace nav::pipeline
