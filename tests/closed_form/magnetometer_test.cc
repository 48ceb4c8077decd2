// Report steps 1-3 on ellipses with known answers, and the weaknesses of the report's rule.
#include "nav/closed_form/magnetometer.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/drive.h"
#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/units.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {
namespace {

struct Ellipse {
  std::vector<double> x, y;
};

// Points on an ellipse with semi-axes a (along angle phi) and b, centred at (cx, cy), starting at
// the +major endpoint. extra_first scales the first point's radius (to pick which end is farthest).
Ellipse MakeEllipse(double a, double b, double phi, double cx, double cy, int count = 720,
                    double extra_first = 1.0) {
  Ellipse e;
  for (int k = 0; k < count; ++k) {
    const double u = 2.0 * kPi * k / count;
    double px = a * std::cos(u), py = b * std::sin(u);
    if (k == 0) px *= extra_first;
    e.x.push_back(cx + std::cos(phi) * px - std::sin(phi) * py);
    e.y.push_back(cy + std::sin(phi) * px + std::cos(phi) * py);
  }
  return e;
}

double CoefficientOfVariation(const std::vector<double>& x, const std::vector<double>& y) {
  const std::vector<double> r = HorizontalMagnitude(x, y);
  return signal::StdDev(r) / signal::Mean(r);
}

TEST(HardIronTest, CentreIsHalfwayBetweenExtremes) {
  // GIVEN a circle of 20 uT offset by (12, -7) uT of hard iron
  const Ellipse e = MakeEllipse(20e-6, 20e-6, 0.0, 12e-6, -7e-6);
  // WHEN the hard iron is estimated
  const HardIronResult r = HardIron(e.x, e.y);
  // THEN C = (max + min) / 2 is the offset and the corrected data is centred
  EXPECT_NEAR(r.center_x_tesla, 12e-6, 1e-12);
  EXPECT_NEAR(r.center_y_tesla, -7e-6, 1e-12);
  EXPECT_NEAR(signal::Mean(r.x_tesla), 0.0, 1e-12);
  EXPECT_EQ(r.samples_used, e.x.size());
}

TEST(HardIronTest, ThrowsWithoutFiniteSamples) {
  const std::vector<double> none = {kNaN};
  EXPECT_THROW(HardIron(none, none), Error);
}

TEST(SoftIronTest, RecoversRotatedStretchedEllipse) {
  // GIVEN an ellipse 30 x 20 uT with its major axis at 30 degrees, hard iron (5, 3) uT
  const Ellipse e = MakeEllipse(30e-6, 20e-6, 30.0 * kDegToRad, 5e-6, 3e-6);
  const double cv_before = CoefficientOfVariation(e.x, e.y);
  // WHEN calibrated with the report's rule
  const MagCalibrationResult r = CalibrateMagnetometer(e.x, e.y, SoftIronOptions{});
  // THEN theta is the axis angle, sigma = a / b, and the result is a circle of radius a
  EXPECT_NEAR(r.soft_iron.theta_rad, 30.0 * kDegToRad, 1e-9);
  EXPECT_NEAR(r.soft_iron.major_radius_tesla, 30e-6, 1e-12);
  EXPECT_NEAR(r.soft_iron.minor_radius_tesla, 20e-6, 1e-12);
  EXPECT_NEAR(r.soft_iron.sigma, 1.5, 1e-9);
  const double cv_after = CoefficientOfVariation(r.soft_iron.x_tesla, r.soft_iron.y_tesla);
  EXPECT_GT(cv_before, 0.1);
  EXPECT_LT(cv_after, 1e-9);
  // AND the same map applied sample by sample gives the same points
  double x = 0, y = 0;
  r.calibration.Apply(e.x[100], e.y[100], &x, &y);
  EXPECT_NEAR(x, r.soft_iron.x_tesla[100], 1e-15);
  EXPECT_NEAR(y, r.soft_iron.y_tesla[100], 1e-15);
}

TEST(SoftIronTest, RotateBackKeepsTheAxesMeaning) {
  // Without rotate-back the calibrated field is rotated by -theta: the yaw gains +theta. With it,
  // a field that was undistorted along the major axis keeps its direction.
  const double theta = 30.0 * kDegToRad;
  const Ellipse e = MakeEllipse(30e-6, 20e-6, theta, 0.0, 0.0);
  SoftIronOptions back;
  back.rotate_back = true;
  const MagCalibrationResult plain = CalibrateMagnetometer(e.x, e.y, SoftIronOptions{});
  const MagCalibrationResult rotated = CalibrateMagnetometer(e.x, e.y, back);
  // The +major endpoint (sample 0) lies at angle theta: with rotate-back it stays there.
  EXPECT_NEAR(std::atan2(rotated.soft_iron.y_tesla[0], rotated.soft_iron.x_tesla[0]), theta, 1e-9);
  EXPECT_NEAR(std::atan2(plain.soft_iron.y_tesla[0], plain.soft_iron.x_tesla[0]), 0.0, 1e-9);
  EXPECT_LT(CoefficientOfVariation(rotated.soft_iron.x_tesla, rotated.soft_iron.y_tesla), 1e-9);
}

TEST(SoftIronWeaknessTest, AsinPicksTheWrongAxisWhenTheFarthestPointHasNegativeX) {
  // GIVEN an ellipse whose major axis is at 150 degrees and whose farthest sample is the
  // endpoint at 150 degrees (x < 0)
  const Ellipse e = MakeEllipse(30e-6, 20e-6, 150.0 * kDegToRad, 0.0, 0.0, 720, 1.0 + 1e-6);
  // WHEN calibrated with asin (the report) and with atan2
  const MagCalibrationResult with_asin = CalibrateMagnetometer(e.x, e.y, SoftIronOptions{});
  SoftIronOptions atan2_rule;
  atan2_rule.angle_rule = SoftIronAngleRule::kAtan2;
  const MagCalibrationResult with_atan2 = CalibrateMagnetometer(e.x, e.y, atan2_rule);
  // THEN asin returns 30 degrees (the mirror of the axis) and stretches the wrong direction,
  EXPECT_NEAR(with_asin.soft_iron.theta_rad * kRadToDeg, 30.0, 1e-3);
  const double cv_asin =
      CoefficientOfVariation(with_asin.soft_iron.x_tesla, with_asin.soft_iron.y_tesla);
  EXPECT_GT(cv_asin, CoefficientOfVariation(e.x, e.y)) << "asin makes the ellipse worse";
  // while atan2 finds 150 degrees and makes a circle.
  EXPECT_NEAR(with_atan2.soft_iron.theta_rad * kRadToDeg, 150.0, 1e-3);
  EXPECT_LT(CoefficientOfVariation(with_atan2.soft_iron.x_tesla, with_atan2.soft_iron.y_tesla),
            1e-5);
}

TEST(SoftIronWeaknessTest, OneNoisySampleSetsSigma) {
  // GIVEN a perfect 25 uT circle (nothing to correct) with a single sample spiking to 22 uT
  Ellipse e = MakeEllipse(25e-6, 25e-6, 0.0, 0.0, 0.0);
  e.x[200] *= 22.0 / 25.0;
  e.y[200] *= 22.0 / 25.0;
  const double cv_before = CoefficientOfVariation(e.x, e.y);
  // WHEN calibrated with the report's rule (minor radius = smallest distance)
  const MagCalibrationResult r = CalibrateMagnetometer(e.x, e.y, SoftIronOptions{});
  // THEN that one sample sets sigma = 25/22 and the calibration distorts the circle
  EXPECT_NEAR(r.soft_iron.sigma, 25.0 / 22.0, 1e-6);
  EXPECT_EQ(r.soft_iron.nearest_index, 200u);
  EXPECT_GT(CoefficientOfVariation(r.soft_iron.x_tesla, r.soft_iron.y_tesla), 5.0 * cv_before);
}

TEST(MagnetometerYawTest, VehicleFrameFormulaIsTheReportsCompassFormula) {
  // For every yaw: the vehicle-frame atan2(m_x, m_y) equals pi/2 - atan2(-M_y, M_x) of the same
  // field in the VN-100 frame (x forward, y right, z down).
  const Eigen::Matrix3d vehicle_to_sensor =
      SensorToVehicleRotation(SensorMounting::kForwardFrd).transpose();
  for (double yaw_deg = -179.0; yaw_deg < 180.0; yaw_deg += 7.0) {
    const double yaw = yaw_deg * kDegToRad;
    const Eigen::Vector3d m_vehicle(20e-6 * std::sin(yaw), 20e-6 * std::cos(yaw), -40e-6);
    const Eigen::Vector3d m_frd = vehicle_to_sensor * m_vehicle;
    const double heading = std::atan2(-m_frd.y(), m_frd.x());  // the report's formula
    EXPECT_NEAR(WrapAngle(MagneticYawEnu(m_vehicle.x(), m_vehicle.y()) - yaw), 0.0, 1e-12);
    EXPECT_NEAR(WrapAngle(CompassHeadingToYawEnu(heading) - yaw), 0.0, 1e-12) << yaw_deg;
  }
}

TEST(MagnetometerYawTest, CalibrationRemovesTheYawErrorOfTheDistortion) {
  // GIVEN a distorted field (hard + soft iron) seen while the yaw turns two full circles
  std::vector<double> x, y, truth;
  const double a = 1.3, b = 0.9, phi = 0.4;  // A = R(phi) diag(a, b) R(phi)^T
  for (int k = 0; k < 1440; ++k) {
    const double yaw = 2.0 * kPi * k / 720.0;
    const double mx = 20e-6 * std::sin(yaw), my = 20e-6 * std::cos(yaw);
    const double u = std::cos(phi) * mx + std::sin(phi) * my,
                 v = -std::sin(phi) * mx + std::cos(phi) * my;
    x.push_back(std::cos(phi) * a * u - std::sin(phi) * b * v + 8e-6);
    y.push_back(std::sin(phi) * a * u + std::cos(phi) * b * v - 4e-6);
    truth.push_back(yaw);
  }
  SoftIronOptions options;
  options.rotate_back = true;
  const MagCalibrationResult cal = CalibrateMagnetometer(x, y, options);
  // WHEN the yaw is computed raw and calibrated
  const MagYawResult r = MagnetometerYaw(x, y, cal.calibration);
  // THEN both are unwrapped (they turn 4 pi) and the calibrated one has a small error
  EXPECT_GT(r.raw_yaw_enu_rad.back() - r.raw_yaw_enu_rad.front(), 3.9 * kPi);
  double worst_raw = 0, worst_cal = 0;
  const double offset_raw = r.raw_yaw_enu_rad[0] - truth[0];
  const double offset_cal = r.calibrated_yaw_enu_rad[0] - truth[0];
  for (std::size_t k = 0; k < truth.size(); ++k) {
    worst_raw =
        std::max(worst_raw, std::fabs(WrapAngle(r.raw_yaw_enu_rad[k] - truth[k] - offset_raw)));
    worst_cal = std::max(worst_cal,
                         std::fabs(WrapAngle(r.calibrated_yaw_enu_rad[k] - truth[k] - offset_cal)));
  }
  EXPECT_GT(worst_raw * kRadToDeg, 20.0);
  EXPECT_LT(worst_cal * kRadToDeg, 1.0);
}

}  // namespace
}  // namespace nav::closed_form
