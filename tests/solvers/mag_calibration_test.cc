// Magnetometer calibration: functors against hand values and numeric derivatives, and fits that
// recover a known distortion from synthetic circles with noise and disturbance bursts.
#include "nav/solvers/mag_calibration.h"

#include <cmath>
#include <iostream>
#include <random>

#include <algorithm>
#include <memory>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/solvers/mag_calibration_factors.h"
#include "nav/solvers/robust_residual.h"
#include "solvers/jacobian_check.h"

namespace nav::solvers {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// Earth field near Boston: 52 uT total, dip 66 deg (ENU: north component, down is -z).
constexpr double kHorizontalT = 52e-6 * 0.40673664;  // cos(66 deg)
constexpr double kVerticalT = -52e-6 * 0.91354546;   // -sin(66 deg)
constexpr double kSigmaT = 1.4e-8 / 0.15811388;      // density / sqrt(0.025 s)

struct Synthetic {
  std::vector<double> yaw_rad;
  std::vector<Eigen::Vector3d> mag_tesla;
  std::vector<Eigen::Vector3d> accel_mps2;
  std::vector<bool> disturbed;  // inside a disturbance burst (no calibration can fix those)
};

// `turns` full circles at 40 Hz (30 s each); roll and pitch oscillate with amplitude tilt_rad;
// raw = D b_vehicle + c + noise, plus `bursts` disturbances of 1 s adding 8 uT.
Synthetic MakeCircles(const Eigen::Matrix3d& distortion, const Eigen::Vector3d& hard_iron,
                      double turns, double tilt_rad, int bursts, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kSigmaT);
  const int n = static_cast<int>(turns * 1200);
  Synthetic data;
  const Eigen::Vector3d field_enu(0.0, kHorizontalT, kVerticalT);
  for (int k = 0; k < n; ++k) {
    const double yaw = WrapAngle(2.0 * kPi * turns * k / n);
    const RollPitch tilt{tilt_rad * std::sin(0.05 * k), tilt_rad * std::cos(0.031 * k)};
    // v_nav = Rz(yaw) R_lv v_vehicle, R_lv = Ry(pitch) Rx(roll).
    const Eigen::Matrix3d r_lv = (Eigen::AngleAxisd(tilt.pitch_rad, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(tilt.roll_rad, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    const Eigen::Matrix3d r_nv = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * r_lv;
    const Eigen::Vector3d b_vehicle = r_nv.transpose() * field_enu;
    Eigen::Vector3d raw = distortion * b_vehicle + hard_iron;
    for (int i = 0; i < 3; ++i) raw(i) += noise(rng);
    data.yaw_rad.push_back(yaw);
    data.mag_tesla.push_back(raw);
    data.accel_mps2.push_back(r_lv.transpose() * Eigen::Vector3d(0.0, 0.0, 9.80665));
    data.disturbed.push_back(false);
  }
  for (int b = 0; b < bursts; ++b) {
    const int start = (b + 1) * n / (bursts + 1);
    const Eigen::Vector3d disturbance = 8e-6 * Eigen::Vector3d(std::cos(b), std::sin(b), 0.3);
    for (int k = start; k < std::min(n, start + 40); ++k) {
      data.mag_tesla[k] += disturbance;
      data.disturbed[k] = true;
    }
  }
  return data;
}

std::vector<Eigen::Vector2d> Horizontal(const std::vector<Eigen::Vector3d>& v) {
  std::vector<Eigen::Vector2d> xy;
  for (const auto& x : v) xy.push_back(x.head<2>());
  return xy;
}

template <typename YawFn>
double HeadingRmsDeg(const Synthetic& data, YawFn yaw_of) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < data.yaw_rad.size(); ++k) {
    if (data.disturbed[k]) continue;
    const double e = WrapAngle(yaw_of(k) - data.yaw_rad[k]);
    sum += e * e;
    ++count;
  }
  return std::sqrt(sum / count) / kDeg;
}

// The lab report's calibration: hard iron (max + min) / 2 per axis; soft iron by rotating the
// farthest sample onto x, scaling x by r_min / r_max and rotating back.
struct ReportCalibration {
  Eigen::Vector2d centre;
  Eigen::Matrix2d soft;
};
ReportCalibration ReportStyle(const std::vector<Eigen::Vector2d>& xy) {
  Eigen::Vector2d lo = xy.front(), hi = xy.front();
  for (const auto& p : xy) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  ReportCalibration cal{(lo + hi) / 2.0, Eigen::Matrix2d::Identity()};
  double r_max = 0.0, r_min = 1e9, angle = 0.0;
  for (const auto& p : xy) {
    const double r = (p - cal.centre).norm();
    if (r > r_max) r_max = r, angle = std::atan2(p.y() - cal.centre.y(), p.x() - cal.centre.x());
    r_min = std::min(r_min, r);
  }
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(angle).toRotationMatrix();
  cal.soft = rot * Eigen::Vector2d(r_min / r_max, 1.0).asDiagonal() * rot.transpose();
  return cal;
}

Eigen::Matrix3d Distortion3d() {
  Eigen::Matrix3d d;
  d << 1.10, 0.06, -0.03, 0.06, 0.92, 0.04, -0.03, 0.04, 1.02;
  return d;
}

MagCalibrationOptions Options(MagFitType type) {
  MagCalibrationOptions options;
  options.fit_type = type;
  return options;
}

TEST(SoftIronFromShape, MatchesHandComputedCholeskyProduct) {
  const double shape[2] = {0.1, 0.2};
  const Eigen::Matrix2d w = SoftIronFromShape<double, 2>(shape);
  EXPECT_NEAR(w(0, 0), std::exp(0.2), 1e-15);
  EXPECT_NEAR(w(0, 1), 0.2 * std::exp(0.1), 1e-15);
  EXPECT_NEAR(w(1, 1), 0.04 + std::exp(-0.2), 1e-15);
  const double shape3[5] = {0.3, -0.2, 0.5, -0.4, 0.7};
  const Eigen::Matrix3d w3 = SoftIronFromShape<double, 3>(shape3);
  EXPECT_NEAR(w3.determinant(), 1.0, 1e-12);
  EXPECT_GT(w3.llt().matrixL()(2, 2), 0.0);
  EXPECT_TRUE(w3.isApprox(w3.transpose()));
}

TEST(MagDistanceResidual, MatchesHandValues) {
  // W = I, c = (1, 2), F = 2, m = (4, 6): |u| = 5, d = 3.
  double centre[2] = {1.0, 2.0}, shape[2] = {0.0, 0.0}, field = 2.0, r = 0.0;
  MagDistanceResidual<2>{{4.0, 6.0}, 1.0, RobustKind::kNone, 1.0}(centre, shape, &field, &r);
  EXPECT_NEAR(r, 3.0, 1e-12);
  // W = diag(4, 1/4) (a = ln 2), c = 0, F = 4, m = (1, 4): u = (4, 1), W u = (16, 1/4),
  // d = (sqrt(17) - 4) sqrt(17) / sqrt(256 + 1/16), whitened by sigma = 0.5.
  double centre0[2] = {0.0, 0.0}, shape_w[2] = {std::log(2.0), 0.0}, f4 = 4.0;
  MagDistanceResidual<2>{{1.0, 4.0}, 0.5, RobustKind::kNone, 1.0}(centre0, shape_w, &f4, &r);
  EXPECT_NEAR(r, (std::sqrt(17.0) - 4.0) * std::sqrt(17.0) / std::sqrt(256.0625) / 0.5, 1e-12);
  // Huber with scale 1 on r = 3: sqrt(2 * 3 - 1).
  MagDistanceResidual<2>{{4.0, 6.0}, 1.0, RobustKind::kHuber, 1.0}(centre, shape, &field, &r);
  EXPECT_NEAR(r, std::sqrt(5.0), 1e-12);
  // Cauchy with scale 1 on r = 3: sqrt(log(1 + 9)).
  MagDistanceResidual<2>{{4.0, 6.0}, 1.0, RobustKind::kCauchy, 1.0}(centre, shape, &field, &r);
  EXPECT_NEAR(r, std::sqrt(std::log(10.0)), 1e-12);
}

TEST(MagDistanceResidual, JacobiansMatchNumericDifferentiation) {
  const std::vector<double> samples = {30e-6,  12e-6, -40e-6, -5e-6, 25e-6,
                                       -44e-6, 8e-6,  -20e-6, -51e-6};
  for (RobustKind loss : {RobustKind::kNone, RobustKind::kHuber, RobustKind::kCauchy}) {
    std::unique_ptr<ceres::CostFunction> cost(
        MagDistanceResidual<3>::Create(samples, 5e-7, loss, 3.0));
    testing::ExpectJacobiansMatchNumeric(
        *cost, {{2e-6, -3e-6, 1e-6}, {0.05, -0.03, 0.02, -0.01, 0.04}, {50e-6}},
        {1e-12, 1e-6, 1e-12});
  }
  std::unique_ptr<ceres::CostFunction> cost2(
      MagDistanceResidual<2>::Create({30e-6, 12e-6, -5e-6, 25e-6}, 5e-7, RobustKind::kHuber, 3.0));
  testing::ExpectJacobiansMatchNumeric(*cost2, {{2e-6, -3e-6}, {0.05, -0.03}, {28e-6}},
                                       {1e-12, 1e-6, 1e-12});
}

// The analytic cost the solver uses: the same residuals as the automatic-differentiation functor
// (outliers included: a huge sample is in Huber's and Cauchy's down-weighted part) and Jacobians
// that match numeric differentiation and the functor's.
TEST(MagDistanceCost, MatchesAutoDiffFunctorAndNumericJacobians) {
  const std::vector<double> samples = {30e-6, 12e-6,  -40e-6, -5e-6, 25e-6, -44e-6,
                                       8e-6,  -20e-6, -51e-6, 80e-6, 70e-6, -10e-6};
  const std::vector<std::vector<double>> point = {
      {2e-6, -3e-6, 1e-6}, {0.05, -0.03, 0.02, -0.01, 0.04}, {50e-6}};
  for (RobustKind loss : {RobustKind::kNone, RobustKind::kHuber, RobustKind::kCauchy}) {
    std::unique_ptr<ceres::CostFunction> analytic(
        MagDistanceCost<3>::Create(samples, 5e-7, loss, 3.0));
    std::unique_ptr<ceres::CostFunction> automatic(
        MagDistanceResidual<3>::Create(samples, 5e-7, loss, 3.0));
    testing::ExpectJacobiansMatchNumeric(*analytic, point, {1e-12, 1e-6, 1e-12});
    std::vector<double> a(4), b(4), ja0(12), ja1(20), ja2(4), jb0(12), jb1(20), jb2(4);
    const double* parameters[] = {point[0].data(), point[1].data(), point[2].data()};
    double* ja[] = {ja0.data(), ja1.data(), ja2.data()};
    double* jb[] = {jb0.data(), jb1.data(), jb2.data()};
    ASSERT_TRUE(analytic->Evaluate(parameters, a.data(), ja));
    ASSERT_TRUE(automatic->Evaluate(parameters, b.data(), jb));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-9 * (1.0 + std::abs(b[i])));
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(ja0[i], jb0[i], 1e-6 * (1.0 + std::abs(jb0[i])));
    for (int i = 0; i < 20; ++i) EXPECT_NEAR(ja1[i], jb1[i], 1e-6 * (1.0 + std::abs(jb1[i])));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(ja2[i], jb2[i], 1e-6 * (1.0 + std::abs(jb2[i])));
  }
  std::unique_ptr<ceres::CostFunction> cost2(
      MagDistanceCost<2>::Create({30e-6, 12e-6, -5e-6, 25e-6}, 5e-7, RobustKind::kCauchy, 3.0));
  testing::ExpectJacobiansMatchNumeric(*cost2, {{2e-6, -3e-6}, {0.05, -0.03}, {28e-6}},
                                       {1e-12, 1e-6, 1e-12});
}

TEST(RollPitchFromGravity, LevelsTheGravityVector) {
  const RollPitch tilt{4.0 * kDeg, -3.0 * kDeg};
  const Eigen::Matrix3d r_lv = (Eigen::AngleAxisd(tilt.pitch_rad, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(tilt.roll_rad, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3d f = r_lv.transpose() * Eigen::Vector3d(0, 0, 9.8);
  const RollPitch estimated = RollPitchFromGravity(f);
  EXPECT_NEAR(estimated.roll_rad, tilt.roll_rad, 1e-12);
  EXPECT_NEAR(estimated.pitch_rad, tilt.pitch_rad, 1e-12);
  const Eigen::Vector3d v(1.0, 2.0, 3.0);
  EXPECT_TRUE(LevelVector(v, tilt).isApprox(r_lv * v, 1e-12));
}

TEST(FitMagEllipse, RecoversDistortionAndBeatsReportBaseline) {
  // GIVEN five planar circles with a skewed soft iron, noise and four disturbance bursts
  Eigen::Matrix3d distortion = Eigen::Matrix3d::Identity();
  distortion.topLeftCorner<2, 2>() << 1.12, 0.07, 0.07, 0.90;
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 3e-6);
  const Synthetic data = MakeCircles(distortion, hard_iron, 5, 0.0, 4, 1);
  const auto xy = Horizontal(data.mag_tesla);
  // WHEN fitting the symmetric 2D model
  const auto result = FitMagEllipse(xy, Options(MagFitType::kSym));
  // THEN the hard iron is within 1 % of the horizontal field and the heading within 0.5 deg RMS
  const Eigen::Vector2d error = result.calibration.hard_iron_tesla - hard_iron.head<2>();
  EXPECT_LT(error.norm(), 0.01 * kHorizontalT) << "hard iron error " << error.transpose();
  const Eigen::Matrix2d expected_w =
      distortion.topLeftCorner<2, 2>().inverse() /
      std::sqrt(distortion.topLeftCorner<2, 2>().inverse().determinant());
  EXPECT_LT((result.calibration.soft_iron - expected_w).norm(), 0.01);
  EXPECT_NEAR(result.calibration.field_tesla,
              kHorizontalT * std::sqrt(distortion.topLeftCorner<2, 2>().determinant()),
              0.005 * kHorizontalT);
  const double rms = HeadingRmsDeg(
      data, [&](std::size_t k) { return CalibratedYawEnu(result.calibration, xy[k]); });
  const ReportCalibration report = ReportStyle(xy);
  const double report_rms = HeadingRmsDeg(data, [&](std::size_t k) {
    const Eigen::Vector2d u = report.soft * (xy[k] - report.centre);
    return MagneticYawEnu(u.x(), u.y());
  });
  std::cout << "[ metric ] 2D sym heading RMS " << rms << " deg, report-style " << report_rms
            << " deg, hard-iron error " << error.norm() * 1e6 << " uT\n";
  EXPECT_LT(rms, 0.5);
  EXPECT_LT(rms, report_rms) << "report-style baseline " << report_rms << " deg";
  EXPECT_GE(result.outliers, 100u);  // the bursts (160 samples) are seen as outliers
  EXPECT_TRUE(result.observability.AllObservable()) << result.observability.message;
  ASSERT_TRUE(result.covariance.has_value()) << result.covariance_message;
  EXPECT_EQ(result.covariance->rows(), 5);
  EXPECT_LT(std::sqrt((*result.covariance)(0, 0)), 0.01 * kHorizontalT);
}

TEST(FitMagEllipse, AutoChoosesEyeForPureHardIronAndSymForSkew) {
  const Eigen::Vector3d hard_iron(5e-6, -4e-6, 0.0);
  const Synthetic round = MakeCircles(Eigen::Matrix3d::Identity(), hard_iron, 3, 0.0, 0, 2);
  const auto eye = FitMagEllipse(Horizontal(round.mag_tesla), Options(MagFitType::kAuto));
  EXPECT_EQ(eye.fit_type, MagFitType::kEye);
  EXPECT_EQ(eye.candidates.size(), 3u);
  Eigen::Matrix3d skew = Eigen::Matrix3d::Identity();
  skew.topLeftCorner<2, 2>() << 1.05, 0.08, 0.08, 0.95;
  const Synthetic skewed = MakeCircles(skew, hard_iron, 3, 0.0, 0, 3);
  const auto sym = FitMagEllipse(Horizontal(skewed.mag_tesla), Options(MagFitType::kAuto));
  EXPECT_EQ(sym.fit_type, MagFitType::kSym);
}

TEST(FitMagEllipse, RejectsNonPositiveNoise) {
  const Synthetic data =
      MakeCircles(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 1, 0.0, 0, 4);
  MagCalibrationOptions options;
  options.noise_density_tesla_per_sqrt_hz = 0.0;
  EXPECT_THROW(FitMagEllipse(Horizontal(data.mag_tesla), options), Error);
  options.noise_density_tesla_per_sqrt_hz = 1e-8;
  options.loss.scale = -1.0;
  EXPECT_THROW(FitMagEllipse(Horizontal(data.mag_tesla), options), Error);
}

TEST(FitMagEllipsoid, RecoversTruthFromTiltedCircles) {
  // GIVEN circles with +-35 deg roll and pitch (the 3D model is excited in every direction)
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 9e-6);
  const Synthetic data = MakeCircles(Distortion3d(), hard_iron, 6, 35.0 * kDeg, 3, 5);
  const auto result = FitMagEllipsoid(data.mag_tesla, Options(MagFitType::kSym));
  EXPECT_TRUE(result.observability.AllObservable()) << result.observability.message;
  const Eigen::Vector3d error = result.calibration.hard_iron_tesla - hard_iron;
  EXPECT_LT(error.norm(), 0.01 * 52e-6) << error.transpose();
  const Eigen::Matrix3d w_true = Distortion3d().inverse();
  EXPECT_LT((result.calibration.soft_iron - w_true / std::cbrt(w_true.determinant())).norm(), 0.01);
  const double rms = HeadingRmsDeg(data, [&](std::size_t k) {
    return CalibratedYawEnu(result.calibration, data.mag_tesla[k], data.accel_mps2[k]);
  });
  EXPECT_LT(rms, 0.5);
  ASSERT_TRUE(result.covariance.has_value()) << result.covariance_message;
  EXPECT_EQ(result.covariance->rows(), 9);
}

TEST(FitMagEllipsoid, ReportsUnobservableParametersOnPlanarCircles) {
  // GIVEN level circles: the field's vertical component never changes in the vehicle frame
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 9e-6);
  const Synthetic data = MakeCircles(Distortion3d(), hard_iron, 5, 0.0, 0, 6);
  // WHEN fitting the 3D model
  const auto result = FitMagEllipsoid(data.mag_tesla, Options(MagFitType::kSym));
  // THEN the z offset and the field magnitude are reported unobservable, the x-y offset is not,
  // and the covariance says it is unavailable instead of crashing
  const auto& names = result.observability.unobservable;
  auto flagged = [&](const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  EXPECT_TRUE(flagged("hard_iron_z")) << result.observability.message;
  EXPECT_TRUE(flagged("field")) << result.observability.message;
  EXPECT_FALSE(flagged("hard_iron_x")) << result.observability.message;
  EXPECT_FALSE(result.covariance.has_value());
  EXPECT_NE(result.covariance_message.find("hard_iron_z"), std::string::npos)
      << result.covariance_message;
}

TEST(FitMagEllipse, TiltCompensationKeepsHeadingOnSlopes) {
  // GIVEN hard-iron-only circles driven with +-5 deg of roll and pitch
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 0.0);
  const Synthetic data = MakeCircles(Eigen::Matrix3d::Identity(), hard_iron, 5, 5.0 * kDeg, 0, 7);
  const auto levelled = LevelledHorizontal(data.mag_tesla, data.accel_mps2);
  const auto raw_xy = Horizontal(data.mag_tesla);
  const auto with_tilt = FitMagEllipse(levelled, Options(MagFitType::kEye));
  const auto without = FitMagEllipse(raw_xy, Options(MagFitType::kEye));
  const double rms_tilt = HeadingRmsDeg(
      data, [&](std::size_t k) { return CalibratedYawEnu(with_tilt.calibration, levelled[k]); });
  const double rms_raw = HeadingRmsDeg(
      data, [&](std::size_t k) { return CalibratedYawEnu(without.calibration, raw_xy[k]); });
  EXPECT_LT(rms_tilt, 0.5 * rms_raw) << "levelled " << rms_tilt << " raw " << rms_raw;
}

TEST(FitMagEllipse, NoiseScaleFromTheData) {
  // GIVEN circles whose scatter is ten times the datasheet's (as on the real lab logs)
  Eigen::Matrix3d distortion = Eigen::Matrix3d::Identity();
  distortion.topLeftCorner<2, 2>() << 1.08, 0.05, 0.05, 0.94;
  const Eigen::Vector3d hard_iron(-12e-6, 7e-6, 3e-6);
  Synthetic data = MakeCircles(distortion, hard_iron, 4, 0.0, 0, 7);
  std::mt19937 rng(8);
  std::normal_distribution<double> extra(0.0, std::sqrt(99.0) * kSigmaT);
  for (auto& m : data.mag_tesla) m += Eigen::Vector3d(extra(rng), extra(rng), 0.0);
  const auto xy = Horizontal(data.mag_tesla);
  // WHEN fitting with the datasheet sigma and with the sigma from the data
  MagCalibrationOptions fixed = Options(MagFitType::kSym);
  fixed.noise_from_data = false;
  const auto datasheet = FitMagEllipse(xy, fixed);
  const auto estimated = FitMagEllipse(xy, Options(MagFitType::kSym));
  // THEN the datasheet sigma makes most samples outliers; the data's sigma is the true scatter
  // (10 kSigmaT, within 15 %) and leaves about the Gaussian 0.3 % beyond 3 sigma
  EXPECT_NEAR(datasheet.noise_sigma_tesla, kSigmaT, 1e-6 * kSigmaT);
  EXPECT_GT(datasheet.outliers, xy.size() / 2);
  EXPECT_NEAR(estimated.noise_sigma_tesla, 10.0 * kSigmaT, 1.5 * kSigmaT);
  EXPECT_LT(estimated.outliers, xy.size() / 50);
  EXPECT_LT((estimated.calibration.hard_iron_tesla - hard_iron.head<2>()).norm(),
            0.01 * kHorizontalT);
  // AND with datasheet-level scatter the datasheet sigma is kept (no second fit)
  const Synthetic clean = MakeCircles(distortion, hard_iron, 4, 0.0, 0, 9);
  EXPECT_NEAR(
      FitMagEllipse(Horizontal(clean.mag_tesla), Options(MagFitType::kSym)).noise_sigma_tesla,
      kSigmaT, 1e-6 * kSigmaT);
}

}  // namespace
}  // namespace nav::solvers
