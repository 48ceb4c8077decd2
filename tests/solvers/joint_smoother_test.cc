// Joint planar smoother: its functors against hand values and numeric derivatives, and a
// simulated city drive with all GPS, with a 60 s outage and without GPS.
#include "nav/solvers/joint_smoother.h"

#include <cmath>
#include <iostream>
#include <memory>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/mag_calibration.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(JointSmootherFactors, MatchHandValuesAndNumericJacobians) {
  // Heading 90 deg (north) at both ends, speeds 9 and 11 over 0.5 s: 5 m north.
  double p0[2] = {1.0, 2.0}, p1[2] = {1.1, 7.0}, yaw0 = M_PI / 2, yaw1 = M_PI / 2;
  double v0 = 9.0, v1 = 11.0, r[2];
  PlanarMotionResidual{0.5, 0.1}(p0, p1, &yaw0, &yaw1, &v0, &v1, r);
  EXPECT_NEAR(r[0], 1.0, 1e-9);  // 0.1 m east / 0.1
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  // Across +-pi the midpoint heading is pi (west), not 0.
  double west0 = M_PI - 0.1, west1 = -M_PI + 0.1, q1[2] = {1.0 - 5.0, 2.0};
  PlanarMotionResidual{0.5, 0.1}(p0, q1, &west0, &west1, &v0, &v1, r);
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  GpsPositionResidual{0.25, Eigen::Vector2d(1.0, 3.0), 2.0}(p0, p1, r);
  EXPECT_NEAR(r[0], (0.75 * 1.0 + 0.25 * 1.1 - 1.0) / 2.0, 1e-12);
  EXPECT_NEAR(r[1], (0.75 * 2.0 + 0.25 * 7.0 - 3.0) / 2.0, 1e-12);
  double offset = 0.2, yaw = 3.1;
  MagHeadingOffsetResidual{-3.0, 0.05}(&yaw, &offset, r);  // wrap(3.1 + 3.0 - 0.2) / 0.05
  EXPECT_NEAR(r[0], (5.9 - 2.0 * M_PI) / 0.05, 1e-9);
  std::unique_ptr<ceres::CostFunction> motion(PlanarMotionResidual::Create(0.5, 0.1));
  testing::ExpectJacobiansMatchNumeric(*motion,
                                       {{1.0, 2.0}, {1.1, 7.0}, {3.0}, {-3.1}, {9.0}, {11.0}});
  std::unique_ptr<ceres::CostFunction> gps(
      GpsPositionResidual::Create(0.25, Eigen::Vector2d(1.0, 3.0), 2.0));
  testing::ExpectJacobiansMatchNumeric(*gps, {{1.0, 2.0}, {1.1, 7.0}});
  std::unique_ptr<ceres::CostFunction> mag(MagHeadingOffsetResidual::Create(-3.0, 0.05));
  testing::ExpectJacobiansMatchNumeric(*mag, {{3.1}, {0.2}});
}

struct SimCase {
  sim::SimulatedDrive drive;
  JointSmootherInput input;
  double t0_s = 0.0;
};

// A city drive (three laps with stops, turns, a roundabout and a U-turn) and the donuts
// calibration of the same car; stationary windows from the truth (an input of the smoother).
SimCase MakeCase() {
  sim::SimulationConfig config;
  config.seed = 31;
  const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(5, 12.0, 4.0));
  std::vector<Eigen::Vector2d> xy;
  for (const auto& s : donuts.drive.imu.samples) xy.push_back(s.mag_tesla.head<2>());
  const MagCalibrationOptions mag_options;
  const MagCalibration2d calibration = FitMagEllipse(xy, mag_options).calibration;
  config.seed = 32;
  const std::string route =
      "yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\nstraight 300\nstop 10\n"
      "turn right 20 90\nstraight 200\nroundabout 12 90\nstraight 300\nuturn left 10\n"
      "straight 400\nstop 5\nlaps 3\n";
  SimCase c{sim::Simulate(config, sim::ParseRouteText(route, "city", 13.0)), {}, 0.0};
  const auto& imu = c.drive.drive.imu.samples;
  c.t0_s = NanosToSeconds(imu.front().time_ns);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    c.input.time_s.push_back(NanosToSeconds(imu[k].time_ns) - c.t0_s);
    c.input.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    c.input.forward_accel_mps2.push_back(imu[k].accel_mps2.x());
    c.input.mag_yaw_enu_rad.push_back(
        CalibratedYawEnu(calibration, Eigen::Vector2d(imu[k].mag_tesla.head<2>())));
    c.input.stationary.push_back(std::abs(c.drive.truth.samples[k].speed_mps) < 1e-3);
  }
  const auto& constants = c.drive.truth.constants;
  const LocalEnu enu(constants.origin_latitude_deg, constants.origin_longitude_deg,
                     constants.origin_altitude_m);
  for (const auto& fix : c.drive.drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    c.input.gps.push_back({NanosToSeconds(fix.time_ns) - c.t0_s, p.head<2>(), fix.hdop});
  }
  return c;
}

JointSmootherOptions Options(const SimCase& c) {
  JointSmootherOptions options;
  options.heading_offset_initial_rad = -c.drive.truth.constants.declination_rad;
  options.gps_latency_s = c.drive.truth.constants.gps_latency_s;
  options.gps_sigma_m = 2.0;
  return options;
}

struct Errors {
  double position_rmse_m = 0.0;
  double heading_rmse_deg = 0.0;
};
Errors Evaluate(const SimCase& c, const JointSmootherResult& result, double from_s = -1e9,
                double to_s = 1e9) {
  double sum_p = 0.0, sum_h = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < c.input.time_s.size(); ++k) {
    const double t = c.input.time_s[k];
    if (t < from_s || t > to_s) continue;
    const auto& truth = c.drive.truth.samples[k];
    sum_p += (result.PositionAt(t) - truth.position_enu_m.head<2>()).squaredNorm();
    const double e = WrapAngle(result.YawAt(t) - truth.yaw_enu_rad);
    sum_h += e * e;
    ++count;
  }
  return {std::sqrt(sum_p / count), std::sqrt(sum_h / count) / kDeg};
}

TEST(SmoothDrive, SimulatedCityDriveAllGpsOutageAndDeadReckoning) {
  const SimCase c = MakeCase();
  // GPS alone, against the truth at the fixes.
  double gps_sum = 0.0;
  for (const auto& g : c.drive.truth.gps) gps_sum += g.error_enu_m.head<2>().squaredNorm();
  const double gps_rmse = std::sqrt(gps_sum / c.drive.truth.gps.size());

  const JointSmootherOptions all = Options(c);
  const JointSmootherResult smoothed = SmoothDrive(c.input, all);
  const Errors e_all = Evaluate(c, smoothed);

  JointSmootherOptions outage = Options(c);
  outage.gps_mode = GpsMode::kOutages;
  outage.outages = {{200.0, 260.0}};
  const JointSmootherResult gap = SmoothDrive(c.input, outage);
  const Errors e_gap = Evaluate(c, gap, 200.0, 260.0);

  JointSmootherOptions none = Options(c);
  none.gps_mode = GpsMode::kNone;
  none.heading_offset_initial_rad = smoothed.heading_offset_rad;  // learned with GPS
  const JointSmootherResult reckoned = SmoothDrive(c.input, none);
  const Errors e_none = Evaluate(c, reckoned);

  std::cout << "[ metric ] joint smoother (" << c.input.time_s.back() << " s, "
            << smoothed.keyframe_time_s.size() << " keyframes, " << smoothed.gps_factors
            << " GPS): position RMSE " << e_all.position_rmse_m << " m (GPS " << gps_rmse
            << " m), heading RMSE " << e_all.heading_rmse_deg << " deg; 60 s outage: RMSE "
            << e_gap.position_rmse_m << " m inside the gap; no GPS: heading RMSE "
            << e_none.heading_rmse_deg << " deg; solve " << smoothed.summary.total_time_in_seconds
            << " s, " << smoothed.summary.iterations.size() << " iterations, linear solver "
            << smoothed.summary.linear_solver_time_in_seconds << " s, jacobians "
            << smoothed.summary.jacobian_evaluation_time_in_seconds << " s\n";
  EXPECT_LT(e_all.position_rmse_m, gps_rmse);
  EXPECT_LT(e_all.heading_rmse_deg, 0.5);
  EXPECT_LT(e_gap.position_rmse_m, 5.0);
  EXPECT_LT(gap.gps_factors, smoothed.gps_factors);
  EXPECT_EQ(reckoned.gps_factors, 0u);
  EXPECT_LT(e_none.heading_rmse_deg, 1.0);
}

TEST(SmoothDrive, RejectsBadInput) {
  JointSmootherInput input;
  input.time_s = {0.0, 0.1, 0.2};
  input.gyro_z_radps = {0, 0, 0};
  input.forward_accel_mps2 = {0, 0, 0};
  input.mag_yaw_enu_rad = {0, 0};
  JointSmootherOptions options;
  EXPECT_THROW(SmoothDrive(input, options), Error);
  input.mag_yaw_enu_rad = {0, 0, 0};
  options.gps_sigma_m = 0.0;
  EXPECT_THROW(SmoothDrive(input, options), Error);
}

}  // namespace
}  // namespace nav::solvers
