#include "nav/geo/geodesy.h"

#include <cmath>
#include <string>

#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/UTMUPS.hpp>

#include "nav/core/error.h"

namespace nav {

UtmCoordinate LatLonToUtm(double latitude_deg, double longitude_deg) {
  if (!std::isfinite(latitude_deg) || !std::isfinite(longitude_deg) ||
      std::abs(latitude_deg) > 84.0 || std::abs(longitude_deg) > 180.0) {
    throw Error("latitude/longitude (" + std::to_string(latitude_deg) + ", " +
                std::to_string(longitude_deg) + ") is outside the UTM range");
  }
  UtmCoordinate utm;
  GeographicLib::UTMUPS::Forward(latitude_deg, longitude_deg, utm.zone, utm.northern, utm.easting_m,
                                 utm.northing_m);
  return utm;
}

Eigen::Vector2d UtmToLatLon(const UtmCoordinate& utm) {
  if (utm.zone < 1 || utm.zone > 60 || !std::isfinite(utm.easting_m) ||
      !std::isfinite(utm.northing_m)) {
    throw Error("UTM coordinate (zone " + std::to_string(utm.zone) + ", " +
                std::to_string(utm.easting_m) + ", " + std::to_string(utm.northing_m) +
                ") is not a valid UTM position");
  }
  double latitude_deg = 0.0, longitude_deg = 0.0;
  GeographicLib::UTMUPS::Reverse(utm.zone, utm.northern, utm.easting_m, utm.northing_m,
                                 latitude_deg, longitude_deg);
  return {latitude_deg, longitude_deg};
}

struct LocalEnu::Impl {
  GeographicLib::LocalCartesian projection;
};

LocalEnu::LocalEnu(double origin_latitude_deg, double origin_longitude_deg,
                   double origin_altitude_m)
    : impl_(std::make_unique<Impl>(Impl{GeographicLib::LocalCartesian(
          origin_latitude_deg, origin_longitude_deg, origin_altitude_m)})) {}

LocalEnu::~LocalEnu() = default;

Eigen::Vector3d LocalEnu::Forward(double latitude_deg, double longitude_deg,
                                  double altitude_m) const {
  Eigen::Vector3d enu;
  impl_->projection.Forward(latitude_deg, longitude_deg, altitude_m, enu.x(), enu.y(), enu.z());
  return enu;
}

Eigen::Vector3d LocalEnu::Reverse(const Eigen::Vector3d& enu_m) const {
  Eigen::Vector3d lla;
  impl_->projection.Reverse(enu_m.x(), enu_m.y(), enu_m.z(), lla.x(), lla.y(), lla.z());
  return lla;
}

}  // namespace nav
