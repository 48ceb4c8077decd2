// Route files, donuts and GPS-track routes.
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/load.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "sim_test_support.h"

namespace nav::sim {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text) {
  try {
    ParseRouteText(text, "route.txt", 13.0);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

TEST(Route, ParseErrorsNameTheLineAndWhatWasExpected) {
  EXPECT_THAT(ErrorOf("straight 10\nturn sideways 10 90\n"),
              HasSubstr("route.txt: line 2: expected left or right, got 'sideways'"));
  EXPECT_THAT(ErrorOf("straight ten\n"),
              HasSubstr("line 1: expected a length in metres (a positive number), got 'ten'"));
  EXPECT_THAT(ErrorOf("\n# c\nturn left 10\n"),
              HasSubstr("line 3: expected 'turn left|right RADIUS_M ANGLE_DEG' (2 arguments"));
  EXPECT_THAT(ErrorOf("fly 10\n"), HasSubstr("line 1: unknown route command 'fly'"));
  EXPECT_THAT(ErrorOf("straight -5\n"), HasSubstr("line 1: expected a length"));
  EXPECT_THAT(ErrorOf("straight 5\nyaw_deg 10\n"), HasSubstr("line 2: yaw_deg must come before"));
  EXPECT_THAT(ErrorOf("# nothing\nstop 5\n"), HasSubstr("route.txt: the route has no segment"));
  EXPECT_THAT(ErrorOf("laps 2.5\nstraight 5\n"), HasSubstr("line 1: laps must be a whole number"));
  EXPECT_THAT(ErrorOf("roundabout 10 -90\n"), HasSubstr("exit angle must be in [-30, 270]"));
  EXPECT_THROW(ReadRouteFile("/nonexistent/route.txt", 13.0), Error);
}

TEST(Route, TurnsChangeTheHeadingByExactlyTheirAngle) {
  const Route route = ParseRouteText(
      "yaw_deg 90\nstraight 50\nturn left 10 90\nturn right 20 45\nroundabout 12 90\n"
      "uturn right 8\n",
      "r", 13.0);
  ASSERT_EQ(route.legs.size(), 1u);
  const Leg& leg = route.legs[0];
  const double end = leg.Evaluate(leg.length_m).tangent_rad;
  // 90 + 90 - 45 + 90 - 180 = 45 degrees.
  EXPECT_NEAR(end, 45.0 * kDegToRad, 1e-12);
  // Curvature is continuous: no jump larger than the transition allows between 1 cm steps.
  double previous = leg.Evaluate(0.0).curvature_per_m;
  for (double s = 0.01; s <= leg.length_m; s += 0.01) {
    const double k = leg.Evaluate(s).curvature_per_m;
    EXPECT_LT(std::abs(k - previous), 1e-3) << s;
    previous = k;
  }
}

TEST(Route, StopsAndReversesSplitLegs) {
  const Route route = ParseRouteText(
      "stop 7\nstraight 20\nstop 4\nstraight 10\nreverse 5\nstraight 10\nlaps 2\n", "r", 13.0);
  // Per lap: [20] stop [10] reverse [5] [10]; the two laps join the last and first straight? No:
  // lap 2 starts with stop 7 which ends the forward leg.
  ASSERT_EQ(route.legs.size(), 8u);
  EXPECT_DOUBLE_EQ(route.initial_dwell_s, 7.0);
  EXPECT_DOUBLE_EQ(route.legs[0].dwell_after_s, 4.0);
  EXPECT_EQ(route.legs[2].direction, -1);
  EXPECT_GE(route.legs[1].dwell_after_s, 1.0);
  EXPECT_DOUBLE_EQ(route.legs[3].dwell_after_s, 7.0);
  // Reversing keeps the vehicle's yaw: the path tangent turns by pi.
  EXPECT_NEAR(route.legs[2].start_tangent_rad, route.legs[1].start_tangent_rad + kPi, 1e-12);
  EXPECT_NEAR(route.total_length_m(), 90.0, 1e-9);
}

TEST(Route, DonutsDriveTheirCircles) {
  SimulationConfig config;
  config.gps_errors = false;
  const SimulatedDrive sim = Simulate(config, DonutsRoute(5, 7.0, 2.5));
  // 5 circles: the yaw turns 10 pi; the path stays within the circle plus the approach.
  double yaw_change = 0.0;
  for (std::size_t k = 1; k < sim.truth.samples.size(); ++k) {
    yaw_change +=
        WrapAngle(sim.truth.samples[k].yaw_enu_rad - sim.truth.samples[k - 1].yaw_enu_rad);
  }
  EXPECT_NEAR(yaw_change, 10.0 * kPi, 1e-6);
  const double duration =
      NanosToSeconds(sim.drive.imu.samples.back().time_ns - sim.drive.imu.samples.front().time_ns);
  EXPECT_GT(duration, 2.0 * kPi * 7.0 * 5.0 / 2.5);
  EXPECT_LT(duration, 2.0 * kPi * 7.0 * 5.0 / 2.5 + 60.0);
}

TEST(Route, GpsTrackBecomesASmoothDrivableRoute) {
  // GIVEN the noisy GPS of a simulated drive, resampled at 1 Hz
  SimulationConfig config;
  const SimulatedDrive source = Simulate(config, testing::MixedRoute());
  std::vector<Eigen::Vector2d> track;
  std::vector<double> times;
  for (const GpsTruth& g : source.truth.gps) {
    track.push_back((g.true_enu_m + g.error_enu_m).head<2>());
    times.push_back(NanosToSeconds(g.time_ns - source.drive.imu.samples.front().time_ns));
  }
  TrackOptions options;
  options.smoothing_sigma_m = 8.0;
  const Route route = RouteFromTrack(track, times, options);
  // THEN the curvature is limited, stops were found, and the length is about the driven one
  ASSERT_GE(route.legs.size(), 2u);
  for (const Leg& leg : route.legs) {
    for (double s = 0.0; s <= leg.length_m; s += 0.5) {
      EXPECT_LE(std::abs(leg.Evaluate(s).curvature_per_m), 1.0 / options.min_radius_m + 1e-12);
    }
  }
  double driven = 0.0;
  for (std::size_t k = 1; k < source.truth.samples.size(); ++k) {
    driven += (source.truth.samples[k].position_enu_m - source.truth.samples[k - 1].position_enu_m)
                  .norm();
  }
  EXPECT_NEAR(route.total_length_m() / driven, 1.0, 0.15);
  // And it can be simulated.
  const SimulatedDrive again = Simulate(config, route);
  EXPECT_GT(again.drive.imu.size(), 1000u);
  EXPECT_THROW(RouteFromTrack({{0, 0}, {1, 0}}, {0, 1}, options), Error);
}

TEST(RouteRealData, AmpomahDrivingTrackBecomesARouteOnTheTrack) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  // GIVEN the real 868-fix GPS track (MANIFEST: path length 4312.9 m, loop closes to 1.1 m)
  const Drive real = LoadDrive({path}, LoadOptions{});
  ASSERT_EQ(real.gps.size(), 868u);
  const GpsFix& first = real.gps.fixes.front();
  const LocalEnu enu(first.latitude_deg, first.longitude_deg);
  std::vector<Eigen::Vector2d> track;
  std::vector<double> times;
  for (const GpsFix& fix : real.gps.fixes) {
    track.push_back(enu.Forward(fix.latitude_deg, fix.longitude_deg).head<2>());
    times.push_back(NanosToSeconds(fix.time_ns - first.time_ns));
  }
  // WHEN it becomes a route and is driven
  const Route route = RouteFromTrack(track, times, TrackOptions{});
  SimulationConfig config = testing::IdealConfig();
  config.imu.rate_hz = 10.0;
  const SimulatedDrive sim = Simulate(config, route);
  // THEN the route has about the track's length and the driven path stays near the track
  EXPECT_NEAR(route.total_length_m(), 4312.9, 0.03 * 4312.9);
  EXPECT_GE(route.legs.size(), 3u) << "the drive stopped at intersections";
  double worst = 0.0;
  for (std::size_t k = 0; k < sim.truth.samples.size(); k += 10) {
    double nearest = 1e9;
    for (const Eigen::Vector2d& p : track) {
      nearest = std::min(nearest, (sim.truth.samples[k].position_enu_m.head<2>() - p).norm());
    }
    worst = std::max(worst, nearest);
  }
  EXPECT_LT(worst, 15.0);
}

}  // namespace
}  // namespace nav::sim
