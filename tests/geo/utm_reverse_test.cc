// UtmToLatLon is the inverse of LatLonToUtm (GeographicLib), used by nav run's GeoJSON export.
#include <cmath>
#include <utility>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/geo/geodesy.h"

namespace nav {
namespace {

TEST(UtmToLatLon, InvertsLatLonToUtm) {
  // Boston (zone 19 north), Sydney (zone 56 south), a point near a zone edge.
  for (const auto& [lat, lon] :
       {std::pair{42.3398, -71.0892}, std::pair{-33.8688, 151.2093}, std::pair{0.5, 5.999}}) {
    const UtmCoordinate utm = LatLonToUtm(lat, lon);
    const Eigen::Vector2d back = UtmToLatLon(utm);
    EXPECT_NEAR(back.x(), lat, 1e-9) << lat << ", " << lon;
    EXPECT_NEAR(back.y(), lon, 1e-9) << lat << ", " << lon;
  }
  // 100 m east of a Boston point is about 100 m / (111 km cos(lat)) of longitude.
  UtmCoordinate utm = LatLonToUtm(42.3398, -71.0892);
  utm.easting_m += 100.0;
  EXPECT_NEAR(UtmToLatLon(utm).y() + 71.0892, 100.0 / (111320.0 * std::cos(42.3398 * M_PI / 180)),
              2e-5);
}

TEST(UtmToLatLon, RejectsInvalidCoordinates) {
  EXPECT_THROW(UtmToLatLon({500000.0, 4.6e6, 0, true}), Error);
  EXPECT_THROW(UtmToLatLon({500000.0, 4.6e6, 61, true}), Error);
  EXPECT_THROW(UtmToLatLon({std::nan(""), 4.6e6, 19, true}), Error);
}

}  // namespace
}  // namespace nav
