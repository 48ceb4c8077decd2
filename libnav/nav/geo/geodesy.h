// Map projections through GeographicLib (never hand-written): UTM for the GPS series, and a local
// ENU frame (x east, y north, z up) with its origin at a chosen fix for everything downstream.
#pragma once

#include <memory>

#include <Eigen/Core>

namespace nav {

struct UtmCoordinate {
  double easting_m = 0.0;
  double northing_m = 0.0;
  int zone = 0;
  bool northern = true;
};

// UTM in the standard zone of the point. Throws nav::Error for latitudes outside UTM's range
// or non-finite input.
UtmCoordinate LatLonToUtm(double latitude_deg, double longitude_deg);
// The inverse: (latitude_deg, longitude_deg) of a UTM coordinate. Throws nav::Error for a zone
// outside 1..60 or non-finite input.
Eigen::Vector2d UtmToLatLon(const UtmCoordinate& utm);

// Local east-north-up coordinates about an origin (GeographicLib::LocalCartesian).
class LocalEnu {
 public:
  LocalEnu(double origin_latitude_deg, double origin_longitude_deg, double origin_altitude_m = 0.0);
  ~LocalEnu();
  LocalEnu(const LocalEnu&) = delete;
  LocalEnu& operator=(const LocalEnu&) = delete;

  Eigen::Vector3d Forward(double latitude_deg, double longitude_deg, double altitude_m = 0.0) const;
  // Returns (latitude_deg, longitude_deg, altitude_m).
  Eigen::Vector3d Reverse(const Eigen::Vector3d& enu_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nav
