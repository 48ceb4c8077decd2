// Unit constants. Everything inside nav is SI: m, s, rad, rad/s, m/s^2, tesla.
// Readers convert at the boundary with these constants and nowhere else.
#pragma once

namespace nav {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kGaussToTesla = 1e-4;
constexpr double kTeslaToGauss = 1e4;
constexpr double kMicroteslaToTesla = 1e-6;
constexpr double kStandardGravityMps2 = 9.80665;

// Earth's field magnitude is 25-65 uT everywhere on the surface; a magnetometer
// inside a car adds hard iron, so the plausible band for detection is wider.
constexpr double kEarthFieldMinTesla = 25e-6;
constexpr double kEarthFieldMaxTesla = 65e-6;

}  // namespace nav
