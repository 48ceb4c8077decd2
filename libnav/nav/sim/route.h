// Routes for the simulator: a planar path of the vehicle's rotation centre, cut into legs driven
// from rest to rest (a stop or a change of direction ends a leg).
//
// A leg's path is given by its curvature k(s) [1/m] along its arc length s [m]: k is known at
// nodes and blended between consecutive nodes with the C2 "smootherstep"
//   k(s) = k_i + (k_{i+1} - k_i) S(x),  S(x) = 6x^5 - 15x^4 + 10x^3,  x = (s - s_i)/(s_{i+1} -
//   s_i),
// so yaw rate and its derivative are continuous. The path's tangent angle (ENU, from east,
// counter-clockwise) is psi(s) = psi_0 + integral of k, written in closed form.
//
// Three sources (docs/simulator.md):
//   - a route file of segments (ParseRouteText / ReadRouteFile): straight, turn, stop, uturn,
//     reverse, roundabout, circles, speed, yaw_deg, transition, laps;
//   - a GPS track (RouteFromTrack): resampled by arc length, smoothed, curvature limited;
//   - donuts (DonutsRoute): n circles at a car park, like the calibration recordings.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace nav::sim {

struct CurveNode {
  double s_m = 0.0;
  double curvature_per_m = 0.0;  // > 0 turns left
};

// Curvature and tangent angle of a path at arc length s.
struct CurvePoint {
  double curvature_per_m = 0.0;        // k(s)
  double curvature_rate_per_m2 = 0.0;  // dk/ds
  double tangent_rad = 0.0;            // psi(s)
};

struct SpeedLimit {
  double s_m = 0.0;        // applies from this arc length on
  double limit_mps = 0.0;  // [m/s]
};

struct Leg {
  double start_tangent_rad = 0.0;  // path tangent at s = 0 (vehicle yaw + pi when reversing)
  int direction = 1;               // +1 forward, -1 reverse (the vehicle's x axis opposes motion)
  double length_m = 0.0;
  std::vector<CurveNode> nodes;           // s strictly increasing, first 0, last length_m
  std::vector<SpeedLimit> limits;         // s increasing, first at 0
  double dwell_after_s = 0.0;             // parked this long after the leg [s]
  std::vector<double> node_tangents_rad;  // psi at each node (ChainLegs fills it)

  CurvePoint Evaluate(double s_m) const;  // s clamped to [0, length]
  double SpeedLimitAt(double s_m) const;
};

struct Route {
  std::vector<Leg> legs;
  double start_yaw_enu_rad = 0.0;  // vehicle yaw before the first leg
  double initial_dwell_s = 0.0;    // parked this long before the first leg (a leading `stop`)
  double total_length_m() const;
};

// Sets each leg's start tangent from the previous leg's end (turned by pi where the direction
// changes) and the first from start_yaw_enu_rad; every route source calls it last.
void ChainLegs(Route& route);

// Parses a route file (`name` is used in errors). One command per line, '#' starts a comment:
//   yaw_deg Y              vehicle yaw at the start, ENU (0 east, 90 north) [deg]
//   speed V                speed limit for the following segments [m/s]
//   transition L           curvature transition length between segments [m] (default 8)
//   straight L             drive L metres straight
//   turn left|right R A    turn of radius R [m] through A [deg]
//   uturn left|right R     180-degree turn of radius R [m]
//   roundabout R E         roundabout of radius R [m], counter-clockwise, leaving with a net
//                          heading change of E [deg] (90 = left, 0 = straight on, -90 = right)
//   circles N R left|right N full circles of radius R [m]
//   reverse L [left|right R]  back up L metres (straight, or on a circle of radius R)
//   stop T                 stop and wait T seconds
//   laps N                 drive the whole list N times (once per file)
// Errors throw nav::Error naming the file and line and what was expected.
Route ParseRouteText(const std::string& text, const std::string& name, double max_speed_mps);
Route ReadRouteFile(const std::string& path, double max_speed_mps);

// The donuts recording: a short straight approach, `circles` left circles of `radius_m` at
// `speed_mps`, a short straight exit.
Route DonutsRoute(int circles, double radius_m, double speed_mps);

struct TrackOptions {
  double resample_step_m = 2.0;    // arc-length spacing of the resampled path [m]
  double smoothing_sigma_m = 6.0;  // Gaussian smoothing of the positions along the path [m]
  double min_radius_m = 5.0;       // curvature limited to 1/min_radius [m]
  double stop_speed_mps = 0.5;     // slower than this between fixes counts as stopped [m/s]
  double min_stop_s = 3.0;         // stops shorter than this are driven through [s]
  double max_speed_mps = 13.0;     // speed limit of the route [m/s]
};

// A drivable route from a GPS track: positions (ENU metres) and times (s). Stopped stretches of
// the track become stops of the same length.
Route RouteFromTrack(const std::vector<Eigen::Vector2d>& track_en_m,
                     const std::vector<double>& track_t_s, const TrackOptions& options);

}  // namespace nav::sim
