// The magnetometer calibration on a real circles recording (ampomah-i, bagpy CSV, gauss), judged
// against the gyro: after calibration the magnetic heading must follow the integrated gyro
// (up to a constant and a linear bias drift) better than without calibration and better than the
// report-style calibration.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "common/test_support.h"
#include "nav/core/frames.h"
#include "nav/io/assembly/load.h"
#include "nav/solvers/mag_calibration.h"

namespace nav::solvers {
namespace {

constexpr double kDeg = M_PI / 180.0;

// RMS [deg] of unwrap(yaw_mag) - integrated gyro after removing a + b t (offset and gyro bias).
double RmsAgainstGyroDeg(const std::vector<double>& t, const std::vector<double>& yaw_mag,
                         const std::vector<double>& yaw_gyro) {
  std::vector<double> unwrapped(yaw_mag.size());
  unwrapped[0] = yaw_mag[0];
  for (std::size_t k = 1; k < yaw_mag.size(); ++k) {
    unwrapped[k] = unwrapped[k - 1] + WrapAngle(yaw_mag[k] - yaw_mag[k - 1]);
  }
  Eigen::MatrixXd a(t.size(), 2);
  Eigen::VectorXd b(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) {
    a(k, 0) = 1.0, a(k, 1) = t[k];
    b(k) = unwrapped[k] - yaw_gyro[k];
  }
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
  return std::sqrt((b - a * x).squaredNorm() / t.size()) / kDeg;
}

TEST(RealCircles, AmpomahCalibrationFollowsTheGyro) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  const Drive drive = LoadDrive({path}, LoadOptions{});
  ASSERT_EQ(drive.imu.size(), 6982u);  // MANIFEST: 6982 rows
  std::vector<double> t, yaw_gyro;
  std::vector<Eigen::Vector2d> xy;
  std::vector<Eigen::Vector3d> xyz;
  double yaw = 0.0;
  for (std::size_t k = 0; k < drive.imu.size(); ++k) {
    const auto& s = drive.imu.samples[k];
    t.push_back(NanosToSeconds(s.time_ns - drive.imu.samples[0].time_ns));
    if (k > 0) yaw += s.gyro_radps.z() * (t[k] - t[k - 1]);
    yaw_gyro.push_back(yaw);
    xy.push_back(s.mag_tesla.head<2>());
    xyz.push_back(s.mag_tesla);
  }
  MagCalibrationOptions options;
  const auto fit = FitMagEllipse(xy, options);
  std::vector<double> yaw_cal, yaw_raw, yaw_report;
  Eigen::Vector2d lo = xy.front(), hi = xy.front();
  for (const auto& p : xy) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Eigen::Vector2d centre = (lo + hi) / 2.0;
  double r_max = 0.0, r_min = 1.0, angle = 0.0;
  for (const auto& p : xy) {
    const double r = (p - centre).norm();
    if (r > r_max) r_max = r, angle = std::atan2(p.y() - centre.y(), p.x() - centre.x());
    r_min = std::min(r_min, r);
  }
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(angle).toRotationMatrix();
  const Eigen::Matrix2d soft =
      rot * Eigen::Vector2d(r_min / r_max, 1.0).asDiagonal() * rot.transpose();
  for (const auto& p : xy) {
    yaw_cal.push_back(CalibratedYawEnu(fit.calibration, p));
    yaw_raw.push_back(MagneticYawEnu(p.x(), p.y()));
    const Eigen::Vector2d u = soft * (p - centre);
    yaw_report.push_back(MagneticYawEnu(u.x(), u.y()));
  }
  const double rms_cal = RmsAgainstGyroDeg(t, yaw_cal, yaw_gyro);
  const double rms_raw = RmsAgainstGyroDeg(t, yaw_raw, yaw_gyro);
  const double rms_report = RmsAgainstGyroDeg(t, yaw_report, yaw_gyro);
  const auto fit3d = FitMagEllipsoid(xyz, options);
  std::cout << "[ metric ] ampomah-i circles: " << MagFitTypeName(fit.fit_type) << " fit, centre "
            << fit.calibration.hard_iron_tesla.transpose() * 1e6 << " uT, F "
            << fit.calibration.field_tesla * 1e6 << " uT, " << fit.outliers << " outliers; heading "
            << "vs gyro RMS " << rms_cal << " deg (report-style " << rms_report << ", raw "
            << rms_raw << "); 3D: " << fit3d.observability.message << "\n";
  EXPECT_LT(rms_cal, rms_report);
  EXPECT_LT(rms_cal, 0.5 * rms_raw);
  EXPECT_FALSE(fit3d.observability.AllObservable());
}

}  // namespace
}  // namespace nav::solvers
