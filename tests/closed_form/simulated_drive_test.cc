// End to end on the simulator (nav/sim): donuts for the calibration, a city route for the drive,
// every figure against the ground truth.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "nav/closed_form/pipeline.h"
#include "nav/core/units.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/metrics/sim_truth.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav::closed_form {
namespace {

constexpr const char* kCity = R"(
yaw_deg 30
speed 12
straight 200
turn left 15 90
straight 150
stop 12
straight 100
turn right 20 90
straight 250
roundabout 14 90
straight 180
stop 15
turn left 12 90
straight 300
turn right 15 120
straight 200
stop 10
straight 150
turn left 20 90
straight 120
)";

struct SimRun {
  sim::SimulatedDrive circles, drive;
  ClosedFormResult result;
  metrics::MetricsTable table;
};

void RunOnSimulation(const ClosedFormOptions& options, SimRun* run) {
  sim::SimulationConfig config;
  config.seed = 11;
  run->circles = sim::Simulate(config, sim::DonutsRoute(4, 8.0, 3.0));
  config.seed = 12;
  config.start_time_unix_s += 600.0;
  run->drive = sim::Simulate(config, sim::ParseRouteText(kCity, "city", 13.0));
  ClosedFormPipeline(options).Run(&run->circles.drive, run->drive.drive, &run->result);
  run->table = metrics::EvaluateClosedForm(run->result, metrics::ClosedFormMetricsOptions{});
}

TEST(SimulatedDriveTest, ReportPipelineAgainstGroundTruth) {
  SimRun run;
  RunOnSimulation(ClosedFormOptions{}, &run);
  const ClosedFormResult& r = run.result;
  std::cout << run.table.ToText();
  for (const Warning& w : r.warnings) std::cout << w.code << ": " << w.message << "\n";
  EXPECT_FALSE(r.HasWarning("imu-low-rate"));
  EXPECT_FALSE(r.HasWarning("no-stationary-window"));
  // The calibration rounds the simulated donuts' field.
  EXPECT_LT(run.table.Get("magnetometer", "circles_cv", "calibrated"),
            run.table.Get("magnetometer", "circles_cv", "raw"));
  // Hard iron: the simulated (9, -14) uT within a microtesla or two.
  for (const metrics::ConstantError& e : metrics::ClosedFormConstantErrors(r, run.drive.truth)) {
    std::cout << e.name << " estimate " << e.estimate << " truth " << e.truth << " error "
              << e.error() << " " << e.unit << "\n";
    if (e.unit == "T") {
      EXPECT_LT(std::fabs(e.error()), 2e-6) << e.name;
    }
  }
  // The 3 stops plus the parked lead-in and lead-out (10 s each) are found from the data.
  EXPECT_GE(r.stationary.windows.size(), 5u);
  // x_c: the least-squares fit of the report's model finds the simulated 0.3 m; the report's mean
  // of per-sample ratios does not (samples where omegadot ~ 0 dominate it).
  EXPECT_NEAR(r.lever_arm.least_squares_m, 0.3, 0.1);
  EXPECT_GT(r.lever_arm.std_m, 1.0);
  // Against the truth (positions in the GPS frame: the truth shifted by the first fix's truth).
  const sim::GpsTruth& first = run.drive.truth.gps.front();
  const metrics::Truth truth = metrics::TruthFromSimulation(
      run.drive.truth, r.t0_ns, first.true_enu_m.head<2>() + first.error_enu_m.head<2>());
  const metrics::TruthMetrics cf = metrics::AgainstTruth(
      truth, r.imu.t_s, r.complementary.yaw_enu_rad, r.forward_velocity.speed_mps,
      r.dead_reckoning.east_aligned_m, r.dead_reckoning.north_aligned_m);
  const metrics::TruthMetrics onboard =
      metrics::AgainstTruth(truth, r.imu.t_s, r.onboard_yaw_rad, {}, {}, {});
  std::cout << "truth: cf heading rms " << cf.heading_rms_deg << " deg, onboard "
            << onboard.heading_rms_deg << " deg, speed rmse " << cf.speed_rmse_mps
            << " m/s, position rms " << cf.position_rms_m << " m\n";
  EXPECT_LT(cf.speed_rmse_mps, 1.5);
  EXPECT_LT(cf.heading_rms_deg, 15.0);
  // The GPS-course metric agrees with the truth metric within the GPS course's own noise.
  EXPECT_NEAR(run.table.Get("heading", "rms", "complementary"), cf.heading_rms_deg, 5.0);
}

TEST(SimulatedDriveTest, FirstOrderFilterBeatsTheReportBlendOnTruth) {
  SimRun report, first_order;
  RunOnSimulation(ClosedFormOptions{}, &report);
  ClosedFormOptions options;
  options.complementary.mode = ComplementaryMode::kFirstOrder;
  options.soft_iron.angle_rule = SoftIronAngleRule::kAtan2;
  RunOnSimulation(options, &first_order);
  const auto heading = [](const SimRun& run) {
    const metrics::Truth truth =
        metrics::TruthFromSimulation(run.drive.truth, run.result.t0_ns, Eigen::Vector2d::Zero());
    return metrics::AgainstTruth(truth, run.result.imu.t_s, run.result.complementary.yaw_enu_rad,
                                 {}, {}, {})
        .heading_rms_deg;
  };
  std::cout << "report blend " << heading(report) << " deg, first order " << heading(first_order)
            << " deg\n";
  EXPECT_LT(heading(first_order), heading(report));
}

}  // namespace
}  // namespace nav::closed_form
