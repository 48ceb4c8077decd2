// Magnetometer hard- and soft-iron calibration as a robust geometric fit (Ceres).
//
// Model (the convention of MATLAB's magcal): the calibrated field
//   u = W (m - c)
// lies on a circle (2D, horizontal components) or a sphere (3D) of radius F:
//   m  raw magnetometer sample in the vehicle frame [T]
//   c  hard-iron offset [T]
//   W  soft-iron correction, symmetric positive definite with det(W) = 1 (dimensionless);
//      det(W) = 1 removes the scale ambiguity between W and F, so F is the field magnitude in
//      the sensor's units (2D: the horizontal field magnitude).
// W is parameterised by its Cholesky factor L (W = L L^T) with a positive diagonal written as
// exponentials whose logs sum to zero, so every parameter value gives an SPD W with det 1:
//   2D: L = [e^a 0; l21 e^-a]                       shape = (a, l21)
//   3D: L = [e^a1 0 0; l21 e^a2 0; l31 l32 e^(-a1-a2)] shape = (a1, a2, l21, l31, l32)
// Fit types (magcal): eye (W = I: hard iron and F only), diag (L diagonal), sym (full W), auto
// (fits all three and keeps the lowest Bayesian information criterion
//   BIC = N ln(2 cost / N) + k ln N,  k = number of free parameters).
//
// Residual (geometric, first-order distance from the sample to the fitted curve in sensor
// space, exact for a circle/sphere, error O(d^2 / F) for an ellipse):
//   d = (|u| - F) |u| / |W u|   [T]   ( = g / |grad g| for g(m) = |W (m - c)| - F )
// whitened by the per-sample noise sigma = density / sqrt(dt) and robustified per sample
// (robust_residual.h). Tilt compensation: the 2D fit takes horizontal components levelled with
// roll and pitch from gravity (LevelledHorizontal), exact for a constant tilt; the 3D fit is the
// exact model and CalibratedYawEnu levels the calibrated 3D field before taking the heading.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <ceres/solver.h>
#include <Eigen/Core>

#include "nav/closed_form/magnetometer.h"
#include "nav/solvers/observability.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {

enum class MagFitType { kEye, kDiag, kSym, kAuto };

inline SolverSettings MagSolverSettings() {
  SolverSettings settings;
  settings.linear_solver = "dense_normal_cholesky";
  // Relative cost change 1e-8 (not 1e-10): the last iterations of a converged fit move the
  // parameters by far less than their standard deviations.
  settings.function_tolerance = 1e-8;
  return settings;
}
MagFitType ParseMagFitType(const std::string& name);  // "eye" | "diag" | "sym" | "auto"
std::string MagFitTypeName(MagFitType type);

template <int kDim>
struct MagCalibration {
  using Vector = Eigen::Matrix<double, kDim, 1>;
  using Matrix = Eigen::Matrix<double, kDim, kDim>;
  Vector hard_iron_tesla = Vector::Zero();  // c
  Matrix soft_iron = Matrix::Identity();    // W, SPD, det 1
  double field_tesla = 0.0;                 // F (2D: horizontal field magnitude)
  Vector Correct(const Vector& raw_tesla) const {
    return soft_iron * (raw_tesla - hard_iron_tesla);
  }
};
using MagCalibration2d = MagCalibration<2>;
using MagCalibration3d = MagCalibration<3>;

struct ScalarPrior {
  double mean = 0.0;
  double sigma = 0.0;  // > 0
};

struct MagCalibrationOptions {
  MagFitType fit_type = MagFitType::kAuto;
  // White-noise density of the magnetometer [T/sqrt(Hz)] (VN-100 datasheet: 140 uGauss/sqrt(Hz))
  // and the sample interval [s]; per-sample sigma = density / sqrt(dt).
  double noise_density_tesla_per_sqrt_hz = 1.4e-8;
  double sample_interval_s = 0.025;
  // Noise scale from the data: after a fit with density / sqrt(dt), the robust scatter of the
  // fitted geometric distances d, 1.4826 MAD(d) (median absolute deviation from the median: it
  // ignores disturbance bursts); when that exceeds 1.5 times the datasheet sigma the fit is
  // repeated with it (every candidate of `auto` with the same sigma, so their BICs stay
  // comparable). Real circles scatter about ten times the datasheet density (vibration,
  // wiring); without this most samples would sit in the loss' linear part.
  bool noise_from_data = true;
  // Robust loss on the whitened distance (scale in sigmas).
  LossSettings loss{"huber", 3.0};
  // Optional prior on F (e.g. the WMM field magnitude at the site), and on the soft-iron shape
  // parameters towards W = I (sigma dimensionless; 0 = no prior).
  std::optional<ScalarPrior> field_prior;
  double soft_iron_prior_sigma = 0.0;
  // Observability tolerances: a parameter whose data-only standard deviation exceeds these is
  // reported unobservable. Hard iron and F relative to F; shape parameters absolute.
  double hard_iron_tolerance_fraction = 0.01;
  double field_tolerance_fraction = 0.01;
  double soft_iron_tolerance = 0.01;
  // 3D only: data thinner than this fraction of F along their least principal axis are planar,
  // and the offset along that axis, F and that axis' soft-iron terms are reported unobservable.
  double min_excitation_fraction = 0.05;
  // 3D on planar data: sigma (relative to F; 0 = off) of weak priors that hold those
  // parameters near the initial guess instead of letting the solver wander along the null space.
  double regularise_unexcited_sigma = 0.1;
  // Samples evaluated per residual block (speed only; the loss is per sample).
  int samples_per_block = 128;
  // Dense normal Cholesky: the Jacobian is tall and thin (N x at most 9) and well scaled (the
  // problem is posed in units of F), so J^T J is cheap and accurate enough; dense QR costs about
  // twice as much per iteration.
  SolverSettings solver = MagSolverSettings();
};

struct MagFitCandidate {
  MagFitType fit_type = MagFitType::kEye;
  double bic = 0.0;
  double rms_distance_tesla = 0.0;
  int free_parameters = 0;
};

template <int kDim>
struct MagCalibrationResult {
  MagCalibration<kDim> calibration;
  MagCalibration<kDim> initial_guess;
  MagFitType fit_type = MagFitType::kEye;   // the fit kept (auto: the one chosen)
  std::vector<MagFitCandidate> candidates;  // every fit tried (one unless auto)
  // Free tangent coordinates, in order: hard_iron_*, soft_iron_* (free ones), field.
  std::vector<std::string> parameter_names;
  // Their covariance from ceres::Covariance (priors included), scaled by the a-posteriori
  // variance factor 2 cost / (N - k); empty when rank deficient (see covariance_message).
  std::optional<Eigen::MatrixXd> covariance;
  std::string covariance_message;
  ObservabilityReport observability;
  ceres::Solver::Summary summary;
  std::size_t samples = 0;
  double noise_sigma_tesla = 0.0;   // per-sample sigma used (see noise_from_data)
  std::size_t outliers = 0;         // samples with |d / sigma| above the loss scale
  double rms_distance_tesla = 0.0;  // RMS of d over the inliers
  double variance_factor = 1.0;     // 2 cost / (N - k)
};

// 2D ellipse fit on horizontal components (x, y) of the vehicle-frame field [T].
MagCalibrationResult<2> FitMagEllipse(const std::vector<Eigen::Vector2d>& mag_tesla,
                                      const MagCalibrationOptions& options,
                                      const std::optional<MagCalibration2d>& initial = {});
// 3D ellipsoid fit on the vehicle-frame field [T].
MagCalibrationResult<3> FitMagEllipsoid(const std::vector<Eigen::Vector3d>& mag_tesla,
                                        const MagCalibrationOptions& options,
                                        const std::optional<MagCalibration3d>& initial = {});

// Closed-form initial guess: linear least-squares circle/sphere fit |m|^2 = 2 c.m + k, one
// re-fit without samples more than 3 median absolute deviations off the radius; W = I.
// Degenerate directions (planar data in 3D) take the minimum-norm solution.
MagCalibration2d InitialCircleFit(const std::vector<Eigen::Vector2d>& mag_tesla);
MagCalibration3d InitialSphereFit(const std::vector<Eigen::Vector3d>& mag_tesla);

// The closed-form (report) calibration as an initial guess: its map B S R(theta) (m - C) with
// rotate-back gives the symmetric W = R(theta)^T diag(1, sigma) R(theta), normalised to det 1;
// without rotate-back the rotation is dropped (it only shifts the heading). F is the median of
// |W (m - C)| over `samples`.
MagCalibration2d InitialFromClosedForm(const closed_form::MagCalibration& closed_form,
                                       const std::vector<Eigen::Vector2d>& samples);

// The 2D shape parameters (a, l21) of an SPD soft iron W (normalised to det 1 first): the
// inverse of SoftIronFromShape (mag_calibration_factors.h). Throws nav::Error if W is not SPD.
Eigen::Vector2d SoftIronShape2d(const Eigen::Matrix2d& soft_iron);

// Tilt from gravity: the accelerometer's specific force at rest is f = R_lv^T (0, 0, g) with
// R_lv = Ry(pitch) Rx(roll), so roll = atan2(f_y, f_z), pitch = atan2(-f_x, hypot(f_y, f_z)).
struct RollPitch {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};
RollPitch RollPitchFromGravity(const Eigen::Vector3d& accel_mps2);
// v_level = Ry(pitch) Rx(roll) v_vehicle: the vector in the frame with z along gravity and x the
// horizontal projection of the vehicle's x axis.
Eigen::Vector3d LevelVector(const Eigen::Vector3d& v_vehicle, const RollPitch& tilt);
// Horizontal components of the raw field levelled with the tilt from accel (input of the 2D fit).
std::vector<Eigen::Vector2d> LevelledHorizontal(const std::vector<Eigen::Vector3d>& mag_tesla,
                                                const std::vector<Eigen::Vector3d>& accel_mps2);

// Yaw (ENU, relative to magnetic north; nav::MagneticYawEnu) from a calibrated field.
double CalibratedYawEnu(const MagCalibration2d& calibration, const Eigen::Vector2d& horizontal);
double CalibratedYawEnu(const MagCalibration3d& calibration, const Eigen::Vector3d& mag_tesla,
                        const Eigen::Vector3d& accel_mps2);

}  // namespace nav::solvers
