// Routes and configurations shared by the simulator tests.
#pragma once

#include <string>

#include "nav/sim/route.h"
#include "nav/sim/sim_config.h"

namespace nav::sim::testing {

// A route with everything: straights, turns, a roundabout, a U-turn, stops, a reverse.
inline const char* kMixedRoute = R"(
yaw_deg 30
speed 12
straight 150
turn left 15 90
straight 80
stop 5
roundabout 14 90
straight 120
turn right 20 60
uturn left 9
straight 60
stop 3
reverse 8 left 7
straight 40
turn right 12 120
straight 100
)";

inline Route MixedRoute() { return ParseRouteText(kMixedRoute, "mixed", 13.0); }

// An ideal IMU and magnetometer (geometry kept), exact GPS.
inline SimulationConfig IdealConfig() {
  SimulationConfig config;
  config.imu_errors = false;
  config.mag_noise = false;
  config.gps_errors = false;
  return config;
}

}  // namespace nav::sim::testing
