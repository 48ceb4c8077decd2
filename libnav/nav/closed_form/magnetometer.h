// Report steps 1-3: hard-iron and soft-iron calibration of the horizontal magnetometer axes from
// the circles recording (figures 1-3), and the magnetometer yaw of the driving recording (figure
// 4).
//
// Everything is in the vehicle frame (x forward, y left, z up), tesla. The report works in the
// VN-100 frame (y right); its y is our -y, which mirrors the ellipse: the angle theta found below
// has the opposite sign of the report's, and the calibrated field is the mirror image of the
// report's, so the yaw computed from it is the same (docs/closed-form.md).
#pragma once

#include <cstddef>
#include <vector>

namespace nav::closed_form {

// ---- Step 1: hard iron (figure 1) --------------------------------------------------------------
struct HardIronResult {
  double center_x_tesla = 0.0;  // C_x = (x_max + x_min) / 2
  double center_y_tesla = 0.0;  // C_y = (y_max + y_min) / 2
  double x_min_tesla = 0.0, x_max_tesla = 0.0, y_min_tesla = 0.0, y_max_tesla = 0.0;
  std::size_t samples_used = 0;          // finite (x, y) pairs
  std::vector<double> x_tesla, y_tesla;  // the circles' field minus C (NaN where the input is)
};

// Throws nav::Error when no finite (x, y) pair exists.
HardIronResult HardIron(const std::vector<double>& mag_x_tesla,
                        const std::vector<double>& mag_y_tesla);

// ---- Step 2: soft iron (figures 2-3) -----------------------------------------------------------
enum class SoftIronAngleRule {
  kAsin,  // the report's theta = asin(y / r) of the farthest point: wrong when that point has x < 0
  kAtan2,  // theta = atan2(y, x) of the farthest point: the major axis' true direction
};

struct SoftIronOptions {
  SoftIronAngleRule angle_rule = SoftIronAngleRule::kAsin;  // the report's rule
  // After scaling, rotate back by +theta so the axes keep their meaning (as many implementations
  // do); the report does not (its "calibrated" data stays rotated by -theta, which shifts
  // every magnetometer yaw by the constant theta: the heading offset absorbs it).
  bool rotate_back = false;
};

struct SoftIronResult {
  double major_radius_tesla = 0.0;  // r = max sqrt(x^2 + y^2) over the hard-iron-corrected data
  double minor_radius_tesla = 0.0;  // min sqrt(x^2 + y^2)
  double theta_rad = 0.0;           // angle of the farthest point, by the chosen rule
  double sigma = 1.0;               // major / minor
  std::size_t farthest_index = 0;
  std::size_t nearest_index = 0;
  std::vector<double> x_tesla, y_tesla;  // calibrated circles data (NaN where the input is)
};

// Input: the hard-iron-corrected field. Throws nav::Error when no finite pair exists or the minor
// radius is zero.
SoftIronResult SoftIron(const std::vector<double>& x_tesla, const std::vector<double>& y_tesla,
                        const SoftIronOptions& options);

// The whole calibration as one map, applied to any recording:
//   m' = B^rb S R(theta) (m - C),  R(theta) = [cos sin; -sin cos],  S = diag(1, sigma),
//   B = R(theta)^T when rotate_back, identity otherwise.
struct MagCalibration {
  double center_x_tesla = 0.0, center_y_tesla = 0.0;
  double theta_rad = 0.0;
  double sigma = 1.0;
  bool rotate_back = false;
  void Apply(double x_tesla, double y_tesla, double* x_out, double* y_out) const;
  // The same map over whole series (cos/sin of theta computed once); outputs are resized.
  void ApplyAll(const std::vector<double>& x_tesla, const std::vector<double>& y_tesla,
                std::vector<double>* x_out, std::vector<double>* y_out) const;
};

MagCalibration MakeCalibration(const HardIronResult& hard, const SoftIronResult& soft,
                               const SoftIronOptions& options);

// Hard + soft iron on a circles recording, with every intermediate series (figures 1-3).
struct MagCalibrationResult {
  HardIronResult hard_iron;
  SoftIronResult soft_iron;
  MagCalibration calibration;
};
MagCalibrationResult CalibrateMagnetometer(const std::vector<double>& mag_x_tesla,
                                           const std::vector<double>& mag_y_tesla,
                                           const SoftIronOptions& options);

// ---- Step 3: magnetometer yaw (figure 4) -------------------------------------------------------
// yaw_enu = atan2(m_x, m_y) in the vehicle frame (nav::MagneticYawEnu), which is exactly the
// report's compass heading atan2(-M_y, M_x) in the VN-100 frame with yaw_enu = pi/2 - heading.
// Unwrapped (numpy.unwrap); relative to magnetic north, so it differs from the GPS course by the
// declination plus any mounting yaw: the metrics remove that constant.
struct MagYawResult {
  std::vector<double> raw_yaw_enu_rad;         // uncalibrated field, unwrapped
  std::vector<double> calibrated_yaw_enu_rad;  // calibrated field, unwrapped
  std::vector<double> calibrated_x_tesla, calibrated_y_tesla;
};
MagYawResult MagnetometerYaw(const std::vector<double>& mag_x_tesla,
                             const std::vector<double>& mag_y_tesla,
                             const MagCalibration& calibration);
void MagnetometerYaw(const std::vector<double>& mag_x_tesla, const std::vector<double>& mag_y_tesla,
                     const MagCalibration& calibration, MagYawResult* out);

// Horizontal field magnitude sqrt(x^2 + y^2) [T] of each sample (NaN where not finite).
std::vector<double> HorizontalMagnitude(const std::vector<double>& x_tesla,
                                        const std::vector<double>& y_tesla);

}  // namespace nav::closed_form
