#include "nav/solvers/mag_calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/strings.h"
#include "nav/signal/signal.h"
#include "nav/solvers/mag_calibration_factors.h"
#include "nav/solvers/priors.h"

namespace nav::solvers {
namespace {

// Centred linear fits whose weak directions (singular value below this fraction of the largest)
// are left at the data's mean: planar data gives c_z = mean(m_z).
constexpr double kInitialFitTruncation = 0.02;

RobustKind RobustKindOf(const LossSettings& loss) {
  if (loss.type == "none") return RobustKind::kNone;
  RequirePositive(loss.scale, "magnetometer loss scale");
  if (loss.type == "huber") return RobustKind::kHuber;
  if (loss.type == "cauchy") return RobustKind::kCauchy;
  throw Error("unknown loss '" + loss.type + "': expected none, huber or cauchy");
}

double Median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// One pass of |m|^2 = 2 c.m + k on samples centred at their mean (weak directions truncated).
template <int kDim>
MagCalibration<kDim> LinearSphereFit(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                                     const std::vector<bool>& use) {
  using Vector = Eigen::Matrix<double, kDim, 1>;
  Vector mean = Vector::Zero();
  int count = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (use[i]) mean += data[i], ++count;
  }
  if (count < kDim + 1)
    throw Error("magnetometer fit needs at least " + std::to_string(kDim + 2) + " usable samples");
  mean /= count;
  double scale = 0.0;  // RMS spread, to condition the system
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (use[i]) scale += (data[i] - mean).squaredNorm();
  }
  scale = std::sqrt(scale / count);
  if (!(scale > 0.0)) throw Error("magnetometer samples are all identical: nothing to fit");
  Eigen::MatrixXd a(count, kDim + 1);
  Eigen::VectorXd b(count);
  int row = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (!use[i]) continue;
    const Vector m = (data[i] - mean) / scale;
    a.row(row).head<kDim>() = 2.0 * m.transpose();
    a(row, kDim) = 1.0;
    b(row) = m.squaredNorm();
    ++row;
  }
  // Normal equations, eigen-decomposed; weak directions (singular value below the truncation
  // fraction of the largest) get no update: the minimum-norm solution.
  const Eigen::MatrixXd normal = a.transpose() * a;
  const Eigen::VectorXd rhs = a.transpose() * b;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(normal);
  const double largest = eigen.eigenvalues().maxCoeff();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(kDim + 1);
  for (int i = 0; i < kDim + 1; ++i) {
    const double lambda = eigen.eigenvalues()(i);
    if (lambda <= kInitialFitTruncation * kInitialFitTruncation * largest) continue;
    x += eigen.eigenvectors().col(i) * (eigen.eigenvectors().col(i).dot(rhs) / lambda);
  }
  MagCalibration<kDim> calibration;
  const Vector centre_scaled = x.template head<kDim>();
  calibration.hard_iron_tesla = mean + scale * centre_scaled;
  const double radius_squared = x(kDim) + centre_scaled.squaredNorm();
  calibration.field_tesla = scale * std::sqrt(std::max(radius_squared, 0.0));
  return calibration;
}

template <int kDim>
MagCalibration<kDim> RobustInitialFit(const std::vector<Eigen::Matrix<double, kDim, 1>>& data) {
  std::vector<bool> use(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) use[i] = data[i].allFinite();
  MagCalibration<kDim> fit = LinearSphereFit<kDim>(data, use);
  // Re-fit without samples more than 3 MAD off the radius (disturbance bursts).
  std::vector<double> radii;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (use[i]) radii.push_back((data[i] - fit.hard_iron_tesla).norm());
  }
  const double median = Median(radii);
  std::vector<double> deviations;
  for (double radius : radii) deviations.push_back(std::abs(radius - median));
  const double mad = Median(deviations);
  if (mad > 0.0) {
    for (std::size_t i = 0; i < data.size(); ++i) {
      if (use[i]) use[i] = std::abs((data[i] - fit.hard_iron_tesla).norm() - median) <= 3.0 * mad;
    }
    fit = LinearSphereFit<kDim>(data, use);
  }
  if (!(fit.field_tesla > 0.0)) fit.field_tesla = median;
  return fit;
}

// Shape parameters of an SPD W (normalised to det 1 first).
template <int kDim>
std::array<double, kMagShapeSize<kDim>> ShapeFromSoftIron(
    const Eigen::Matrix<double, kDim, kDim>& w) {
  const double det = w.determinant();
  if (!(det > 0.0)) throw Error("initial soft-iron matrix is not positive definite");
  const Eigen::Matrix<double, kDim, kDim> normalised = w / std::pow(det, 1.0 / kDim);
  const Eigen::LLT<Eigen::Matrix<double, kDim, kDim>> llt(normalised);
  if (llt.info() != Eigen::Success)
    throw Error("initial soft-iron matrix is not positive definite");
  const Eigen::Matrix<double, kDim, kDim> l = llt.matrixL();
  std::array<double, kMagShapeSize<kDim>> shape{};
  if constexpr (kDim == 2) {
    shape = {std::log(l(0, 0)), l(1, 0)};
  } else {
    shape = {std::log(l(0, 0)), std::log(l(1, 1)), l(1, 0), l(2, 0), l(2, 1)};
  }
  return shape;
}

// Indices of the off-diagonal shape parameters (held constant by the diag fit).
template <int kDim>
std::vector<int> OffDiagonalShapeIndices() {
  if constexpr (kDim == 2) {
    return {1};
  } else {
    return {2, 3, 4};
  }
}

template <int kDim>
std::vector<std::string> ShapeNames(MagFitType type) {
  std::vector<std::string> names;
  if (type == MagFitType::kEye) return names;
  if constexpr (kDim == 2) {
    names = {"soft_iron_log_l11"};
    if (type == MagFitType::kSym) names.push_back("soft_iron_l21");
  } else {
    names = {"soft_iron_log_l11", "soft_iron_log_l22"};
    if (type == MagFitType::kSym) {
      names.insert(names.end(), {"soft_iron_l21", "soft_iron_l31", "soft_iron_l32"});
    }
  }
  return names;
}

// Excitation check of the 3D fit. The Jacobian test alone is fooled by planar data: points on a
// plane ellipse lie on a 4-parameter family of ellipsoids, and only the noise across the plane
// (a statistical, not a geometric, effect) picks one of them. So the thickness of the data along
// its least principal axis n is compared with min_excitation_fraction * F; below it, the
// offset along n, F and the soft-iron terms of n's row are reported unobservable.
struct Excitation {
  bool planar = false;
  int axis = 2;            // vehicle axis closest to the data's least principal axis
  double thickness = 0.0;  // RMS spread along that axis [input unit]
};

Excitation MeasureExcitation(const std::vector<Eigen::Vector3d>& data, double field,
                             const MagCalibrationOptions& options) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& m : data) {
    if (m.allFinite()) mean += m, ++count;
  }
  mean /= std::max(count, 1);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& m : data) {
    if (m.allFinite()) scatter += (m - mean) * (m - mean).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter / std::max(count, 1));
  Excitation excitation;
  excitation.thickness = std::sqrt(std::max(eigen.eigenvalues()(0), 0.0));
  excitation.planar = excitation.thickness < options.min_excitation_fraction * field;
  eigen.eigenvectors().col(0).cwiseAbs().maxCoeff(&excitation.axis);
  return excitation;
}

// Shape indices of the soft-iron terms coupling `axis` to the others (l21, l31, l32 = 2, 3, 4).
std::vector<int> RowTermIndices(int axis) {
  const std::vector<std::vector<int>> rows = {{2, 3}, {2, 4}, {3, 4}};
  return rows[axis];
}

void AddExcitationCheck(const Excitation& excitation, const MagCalibrationOptions& options,
                        const std::vector<std::string>& free_names, ObservabilityReport* report) {
  if (!excitation.planar) return;
  const int axis = excitation.axis;
  const double thickness = excitation.thickness;
  const char* axis_names[] = {"x", "y", "z"};
  std::vector<std::string> names = {std::string("hard_iron_") + axis_names[axis], "field"};
  const std::vector<std::vector<std::string>> row_terms = {{"soft_iron_l21", "soft_iron_l31"},
                                                           {"soft_iron_l21", "soft_iron_l32"},
                                                           {"soft_iron_l31", "soft_iron_l32"}};
  names.insert(names.end(), row_terms[axis].begin(), row_terms[axis].end());
  std::string added;
  for (const auto& name : names) {
    if (std::find(free_names.begin(), free_names.end(), name) == free_names.end()) continue;
    for (auto& parameter : report->parameters) {
      if (parameter.name == name) parameter.observable = false;
    }
    if (std::find(report->unobservable.begin(), report->unobservable.end(), name) ==
        report->unobservable.end()) {
      report->unobservable.push_back(name);
      AppendToList(added, name);
    }
  }
  std::ostringstream message;
  message << "data span a plane (thickness " << thickness * 1e6 << " uT along axis "
          << axis_names[axis] << ", below " << options.min_excitation_fraction * 100.0
          << " % of the field): unobservable " << added
          << "; add tilted samples or a field-magnitude prior";
  if (added.empty()) return;
  const bool was_clean = report->message.rfind("all ", 0) == 0;
  report->message = was_clean ? message.str() : report->message + "; " + message.str();
}

int FreeParameters(int dim, MagFitType type) {
  const int shape = type == MagFitType::kEye    ? 0
                    : type == MagFitType::kDiag ? dim - 1
                                                : (dim == 2 ? 2 : 5);
  return dim + shape + 1;
}

// The per-sample sigma [T]: the datasheet's density / sqrt(dt), or, with noise_from_data, at
// least 1.4826 times the median absolute deviation of the geometric distances at the guess.
template <int kDim>
double NoiseSigma(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                  const MagCalibrationOptions& options, const MagCalibration<kDim>& guess) {
  const double datasheet = SampleSigma(options.noise_density_tesla_per_sqrt_hz,
                                       options.sample_interval_s, "magnetometer noise density");
  if (!options.noise_from_data) return datasheet;
  std::vector<double> samples;
  for (const auto& m : data) {
    if (m.allFinite()) samples.insert(samples.end(), m.data(), m.data() + kDim);
  }
  if (samples.size() < 3 * kDim) return datasheet;
  const std::size_t count = samples.size() / kDim;
  // Distances in tesla: sigma 1 (the functor divides by it), no loss.
  const MagDistanceResidual<kDim> distance{std::move(samples), 1.0, RobustKind::kNone, 1.0};
  std::array<double, kMagShapeSize<kDim>> shape = ShapeFromSoftIron<kDim>(guess.soft_iron);
  double field = guess.field_tesla;
  std::vector<double> d(count);
  distance(guess.hard_iron_tesla.data(), shape.data(), &field, d.data());
  const double robust = signal::RobustSigmaAboutMedian(d);
  return std::isfinite(robust) ? std::max(datasheet, robust) : datasheet;
}

// The unknowns of one fit in units of the initial field magnitude `unit` (samples, centre and F
// all O(1)), so that Ceres' rank tests and the covariance are not dominated by unit scaling.
template <int kDim>
struct ScaledUnknowns {
  double unit = 1.0;                      // [T]
  Eigen::Matrix<double, kDim, 1> centre;  // hard iron / unit
  std::array<double, kMagShapeSize<kDim>> shape{};
  double field = 1.0;  // F / unit
};

template <int kDim>
ScaledUnknowns<kDim> ScaledInitial(const MagCalibration<kDim>& initial, MagFitType type) {
  ScaledUnknowns<kDim> x;
  x.unit = initial.field_tesla > 0.0 ? initial.field_tesla : 1.0;
  x.centre = initial.hard_iron_tesla / x.unit;
  if (type != MagFitType::kEye) x.shape = ShapeFromSoftIron<kDim>(initial.soft_iron);
  if (type == MagFitType::kDiag) {
    for (int index : OffDiagonalShapeIndices<kDim>()) x.shape[index] = 0.0;
  }
  x.field = initial.field_tesla / x.unit;
  return x;
}

// The priors of the options: field magnitude, soft iron about the identity.
template <int kDim>
void AddOptionPriors(MagFitType type, const MagCalibrationOptions& options, ScaledUnknowns<kDim>& x,
                     ceres::Problem& problem) {
  if (options.field_prior) {
    RequirePositive(options.field_prior->sigma, "field magnitude prior sigma");
    problem.AddResidualBlock(GaussianPriorResidual<1>::Create(
                                 Eigen::Matrix<double, 1, 1>(options.field_prior->mean / x.unit),
                                 Eigen::Matrix<double, 1, 1>(options.field_prior->sigma / x.unit)),
                             nullptr, &x.field);
  }
  if (options.soft_iron_prior_sigma > 0.0 && type != MagFitType::kEye) {
    using ShapeVector = Eigen::Matrix<double, kMagShapeSize<kDim>, 1>;
    problem.AddResidualBlock(
        GaussianPriorResidual<kMagShapeSize<kDim>>::Create(
            ShapeVector::Zero(), ShapeVector::Constant(options.soft_iron_prior_sigma)),
        nullptr, x.shape.data());
  }
}

// 3D on planar data: weak priors (regularise_unexcited_sigma, in units of F) hold the offset
// along the unexcited axis, F and that axis' soft-iron terms near the initial guess, so the
// solver does not wander along the null space; they are still reported unobservable. Returns the
// data's excitation (2D: none measured).
template <int kDim>
Excitation AddUnexcitedAxisPriors(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                                  MagFitType type, const MagCalibrationOptions& options,
                                  const MagCalibration<kDim>& initial, ScaledUnknowns<kDim>& x,
                                  ceres::Problem& problem) {
  Excitation excitation;
  if constexpr (kDim == 3) {
    excitation = MeasureExcitation(data, initial.field_tesla, options);
    const double sigma_prior = options.regularise_unexcited_sigma;
    if (excitation.planar && sigma_prior > 0.0) {
      constexpr double kFree = 1e9;  // no weight on the other coordinates
      Eigen::Vector3d centre_sigma = Eigen::Vector3d::Constant(kFree);
      centre_sigma(excitation.axis) = sigma_prior;
      problem.AddResidualBlock(GaussianPriorResidual<3>::Create(x.centre, centre_sigma), nullptr,
                               x.centre.data());
      if (!options.field_prior) {
        problem.AddResidualBlock(
            GaussianPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(x.field),
                                             Eigen::Matrix<double, 1, 1>(sigma_prior)),
            nullptr, &x.field);
      }
      if (type == MagFitType::kSym) {
        Eigen::Matrix<double, 5, 1> shape_sigma = Eigen::Matrix<double, 5, 1>::Constant(kFree);
        for (int index : RowTermIndices(excitation.axis)) shape_sigma(index) = sigma_prior;
        problem.AddResidualBlock(
            GaussianPriorResidual<5>::Create(Eigen::Matrix<double, 5, 1>::Zero(), shape_sigma),
            nullptr, x.shape.data());
      }
    }
  }
  return excitation;
}

// Geometric distances at the solution without the loss: inlier RMS and outlier count; the
// a-posteriori variance factor 2 cost / (n - k) and the candidate's BIC n log(2 cost / n) + k log
// n.
template <int kDim>
void AddFitStatistics(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                      const MagCalibrationOptions& options, ScaledUnknowns<kDim>& x,
                      MagCalibrationResult<kDim>* result) {
  const RobustKind loss = RobustKindOf(options.loss);
  const double sigma = result->noise_sigma_tesla;
  const std::size_t used = result->samples;
  std::vector<double> all;
  all.reserve(used * kDim);
  for (const auto& m : data) {
    if (!m.allFinite()) continue;
    for (int i = 0; i < kDim; ++i) all.push_back(m(i) / x.unit);
  }
  const MagDistanceResidual<kDim> distance{std::move(all), 1.0 / x.unit, RobustKind::kNone, 1.0};
  std::vector<double> d(used);
  distance(x.centre.data(), x.shape.data(), &x.field, d.data());
  double sum_squares = 0.0;
  std::size_t inliers = 0;
  for (double value : d) {
    if (loss != RobustKind::kNone && std::abs(value / sigma) > options.loss.scale) {
      ++result->outliers;
    } else {
      sum_squares += value * value;
      ++inliers;
    }
  }
  result->rms_distance_tesla = inliers > 0 ? std::sqrt(sum_squares / inliers) : 0.0;

  const int k = FreeParameters(kDim, result->fit_type);
  const double n = static_cast<double>(used);
  const double cost = std::max(result->summary.final_cost, 1e-300);
  result->variance_factor = n > k ? 2.0 * cost / (n - k) : 1.0;
  result->candidates.push_back({result->fit_type, n * std::log(2.0 * cost / n) + k * std::log(n),
                                result->rms_distance_tesla, k});
}

// Observability of the free tangent coordinates (names and tolerances) and their covariance in
// tesla, scaled by the variance factor; withheld when a coordinate is not observable.
template <int kDim>
void AddObservabilityAndCovariance(ceres::Problem& problem,
                                   const std::vector<ceres::ResidualBlockId>& data_blocks,
                                   const Excitation& excitation,
                                   const MagCalibrationOptions& options, ScaledUnknowns<kDim>& x,
                                   MagCalibrationResult<kDim>* result) {
  const double unit = x.unit;
  const char* axes[] = {"hard_iron_x", "hard_iron_y", "hard_iron_z"};
  ParameterBlockInfo centre_info{x.centre.data(), {}, {}, unit};
  for (int i = 0; i < kDim; ++i) {
    centre_info.names.push_back(axes[i]);
    centre_info.tolerances.push_back(options.hard_iron_tolerance_fraction * x.field);  // [unit]
  }
  ParameterBlockInfo shape_info{x.shape.data(), ShapeNames<kDim>(result->fit_type), {}};
  shape_info.tolerances.assign(shape_info.names.size(), options.soft_iron_tolerance);
  ParameterBlockInfo field_info{
      &x.field, {"field"}, {options.field_tolerance_fraction * x.field}, unit};
  for (const auto* info : {&centre_info, &shape_info, &field_info}) {
    result->parameter_names.insert(result->parameter_names.end(), info->names.begin(),
                                   info->names.end());
  }
  result->observability = AnalyseObservability(problem, {centre_info, shape_info, field_info},
                                               data_blocks, result->variance_factor);
  if constexpr (kDim == 3) {
    AddExcitationCheck(excitation, options, result->parameter_names, &result->observability);
  }
  result->covariance = TangentCovariance(problem, {x.centre.data(), x.shape.data(), &x.field},
                                         &result->covariance_message, true);
  if (result->covariance && !result->observability.AllObservable()) {
    result->covariance.reset();
    result->covariance_message = "covariance withheld: it would reflect noise, not excitation";
  }
  if (result->covariance) {
    // Back to tesla for the centre and F rows/columns, then the a-posteriori variance factor.
    Eigen::VectorXd to_si = Eigen::VectorXd::Ones(result->covariance->rows());
    to_si.head<kDim>().setConstant(unit);
    to_si(to_si.size() - 1) = unit;
    *result->covariance = to_si.asDiagonal() * *result->covariance * to_si.asDiagonal();
    *result->covariance *= result->variance_factor;
    result->covariance_message = "ok";
  } else {
    result->covariance_message += "; " + result->observability.message;
  }
}

template <int kDim>
MagCalibrationResult<kDim> FitOnce(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                                   MagFitType type, const MagCalibrationOptions& options,
                                   const MagCalibration<kDim>& initial, double sigma) {
  const RobustKind loss = RobustKindOf(options.loss);
  if (options.samples_per_block <= 0) throw Error("samples per block must be positive");
  ScaledUnknowns<kDim> x = ScaledInitial(initial, type);

  // Geometric distance residuals of the samples, samples_per_block to a block.
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> data_blocks;
  std::vector<double> chunk;
  std::size_t used = 0;
  auto flush = [&]() {
    if (chunk.empty()) return;
    data_blocks.push_back(problem.AddResidualBlock(
        MagDistanceCost<kDim>::Create(std::move(chunk), sigma / x.unit, loss, options.loss.scale),
        nullptr, x.centre.data(), x.shape.data(), &x.field));
    chunk.clear();
  };
  for (const auto& m : data) {
    if (!m.allFinite()) continue;
    for (int i = 0; i < kDim; ++i) chunk.push_back(m(i) / x.unit);
    ++used;
    if (static_cast<int>(chunk.size()) == kDim * options.samples_per_block) flush();
  }
  flush();
  if (type == MagFitType::kEye) {
    problem.SetParameterBlockConstant(x.shape.data());
  } else if (type == MagFitType::kDiag) {
    problem.SetManifold(x.shape.data(), new ceres::SubsetManifold(kMagShapeSize<kDim>,
                                                                  OffDiagonalShapeIndices<kDim>()));
  }
  AddOptionPriors(type, options, x, problem);
  const Excitation excitation = AddUnexcitedAxisPriors(data, type, options, initial, x, problem);

  MagCalibrationResult<kDim> result;
  result.noise_sigma_tesla = sigma;
  result.initial_guess = initial;
  result.fit_type = type;
  result.samples = used;
  ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (!result.summary.IsSolutionUsable()) {
    throw Error("magnetometer " + MagFitTypeName(type) + " fit failed: " + result.summary.message);
  }
  result.calibration.hard_iron_tesla = x.centre * x.unit;
  result.calibration.soft_iron = SoftIronFromShape<double, kDim>(x.shape.data());
  result.calibration.field_tesla = x.field * x.unit;
  AddFitStatistics(data, options, x, &result);
  AddObservabilityAndCovariance(problem, data_blocks, excitation, options, x, &result);
  return result;
}

template <int kDim>
MagCalibrationResult<kDim> FitWithSigma(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                                        const MagCalibrationOptions& options,
                                        const MagCalibration<kDim>& guess, double sigma) {
  if (options.fit_type != MagFitType::kAuto)
    return FitOnce<kDim>(data, options.fit_type, options, guess, sigma);
  std::vector<MagCalibrationResult<kDim>> fits;
  for (MagFitType type : {MagFitType::kEye, MagFitType::kDiag, MagFitType::kSym}) {
    fits.push_back(FitOnce<kDim>(data, type, options, guess, sigma));
  }
  std::size_t best = 0;
  std::vector<MagFitCandidate> candidates;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    candidates.push_back(fits[i].candidates.front());
    if (fits[i].candidates.front().bic < fits[best].candidates.front().bic) best = i;
  }
  MagCalibrationResult<kDim> chosen = std::move(fits[best]);
  chosen.candidates = candidates;
  return chosen;
}

// With noise_from_data: fitted with the datasheet sigma, then, when the robust scatter of the
// fitted distances (NoiseSigma at the fit) exceeds 1.5 times that sigma, fitted again from the
// same guess with the data's sigma (every candidate of auto with the same one).
template <int kDim>
MagCalibrationResult<kDim> Fit(const std::vector<Eigen::Matrix<double, kDim, 1>>& data,
                               const MagCalibrationOptions& options,
                               const std::optional<MagCalibration<kDim>>& initial) {
  const MagCalibration<kDim> guess = initial ? *initial : RobustInitialFit<kDim>(data);
  const double datasheet = SampleSigma(options.noise_density_tesla_per_sqrt_hz,
                                       options.sample_interval_s, "magnetometer noise density");
  MagCalibrationResult<kDim> fit = FitWithSigma<kDim>(data, options, guess, datasheet);
  if (!options.noise_from_data) return fit;
  const double scatter = NoiseSigma<kDim>(data, options, fit.calibration);
  if (!(scatter > 1.5 * datasheet)) return fit;
  return FitWithSigma<kDim>(data, options, guess, scatter);
}

}  // namespace

MagFitType ParseMagFitType(const std::string& name) {
  if (name == "eye") return MagFitType::kEye;
  if (name == "diag") return MagFitType::kDiag;
  if (name == "sym") return MagFitType::kSym;
  if (name == "auto") return MagFitType::kAuto;
  throw Error("unknown magnetometer fit type '" + name + "': expected eye, diag, sym or auto");
}

std::string MagFitTypeName(MagFitType type) {
  switch (type) {
    case MagFitType::kEye:
      return "eye";
    case MagFitType::kDiag:
      return "diag";
    case MagFitType::kSym:
      return "sym";
    case MagFitType::kAuto:
      return "auto";
  }
  return "?";
}

MagCalibrationResult<2> FitMagEllipse(const std::vector<Eigen::Vector2d>& mag_tesla,
                                      const MagCalibrationOptions& options,
                                      const std::optional<MagCalibration2d>& initial) {
  return Fit<2>(mag_tesla, options, initial);
}

MagCalibrationResult<3> FitMagEllipsoid(const std::vector<Eigen::Vector3d>& mag_tesla,
                                        const MagCalibrationOptions& options,
                                        const std::optional<MagCalibration3d>& initial) {
  return Fit<3>(mag_tesla, options, initial);
}

MagCalibration2d InitialCircleFit(const std::vector<Eigen::Vector2d>& mag_tesla) {
  return RobustInitialFit<2>(mag_tesla);
}

MagCalibration3d InitialSphereFit(const std::vector<Eigen::Vector3d>& mag_tesla) {
  return RobustInitialFit<3>(mag_tesla);
}

MagCalibration2d InitialFromClosedForm(const closed_form::MagCalibration& closed_form,
                                       const std::vector<Eigen::Vector2d>& samples) {
  if (!(closed_form.sigma > 0.0)) throw Error("closed-form soft iron has sigma <= 0");
  const double c = std::cos(closed_form.theta_rad), s = std::sin(closed_form.theta_rad);
  Eigen::Matrix2d rotation;
  rotation << c, s, -s, c;  // R(theta)
  const Eigen::Matrix2d w =
      rotation.transpose() * Eigen::Vector2d(1.0, closed_form.sigma).asDiagonal() * rotation;
  MagCalibration2d calibration;
  calibration.hard_iron_tesla = {closed_form.center_x_tesla, closed_form.center_y_tesla};
  calibration.soft_iron = w / std::sqrt(w.determinant());
  std::vector<double> radii;
  for (const auto& m : samples) {
    if (m.allFinite()) radii.push_back(calibration.Correct(m).norm());
  }
  if (radii.empty()) throw Error("closed-form initial guess: no finite magnetometer sample");
  calibration.field_tesla = Median(radii);
  return calibration;
}

RollPitch RollPitchFromGravity(const Eigen::Vector3d& accel_mps2) {
  return {std::atan2(accel_mps2.y(), accel_mps2.z()),
          std::atan2(-accel_mps2.x(), std::hypot(accel_mps2.y(), accel_mps2.z()))};
}

Eigen::Vector3d LevelVector(const Eigen::Vector3d& v_vehicle, const RollPitch& tilt) {
  const double cr = std::cos(tilt.roll_rad), sr = std::sin(tilt.roll_rad);
  const double cp = std::cos(tilt.pitch_rad), sp = std::sin(tilt.pitch_rad);
  // Rx(roll): y' = c y - s z, z' = s y + c z; then Ry(pitch): x'' = c x + s z', z'' = -s x + c z'.
  const double y1 = cr * v_vehicle.y() - sr * v_vehicle.z();
  const double z1 = sr * v_vehicle.y() + cr * v_vehicle.z();
  return {cp * v_vehicle.x() + sp * z1, y1, -sp * v_vehicle.x() + cp * z1};
}

std::vector<Eigen::Vector2d> LevelledHorizontal(const std::vector<Eigen::Vector3d>& mag_tesla,
                                                const std::vector<Eigen::Vector3d>& accel_mps2) {
  if (mag_tesla.size() != accel_mps2.size()) {
    throw Error("tilt compensation needs one accelerometer sample per magnetometer sample (got " +
                std::to_string(accel_mps2.size()) + " and " + std::to_string(mag_tesla.size()) +
                ")");
  }
  std::vector<Eigen::Vector2d> horizontal(mag_tesla.size());
  for (std::size_t i = 0; i < mag_tesla.size(); ++i) {
    horizontal[i] = LevelVector(mag_tesla[i], RollPitchFromGravity(accel_mps2[i])).head<2>();
  }
  return horizontal;
}

Eigen::Vector2d SoftIronShape2d(const Eigen::Matrix2d& soft_iron) {
  const auto shape = ShapeFromSoftIron<2>(soft_iron);
  return {shape[0], shape[1]};
}

double CalibratedYawEnu(const MagCalibration2d& calibration, const Eigen::Vector2d& horizontal) {
  const Eigen::Vector2d u = calibration.Correct(horizontal);
  return MagneticYawEnu(u.x(), u.y());
}

double CalibratedYawEnu(const MagCalibration3d& calibration, const Eigen::Vector3d& mag_tesla,
                        const Eigen::Vector3d& accel_mps2) {
  const Eigen::Vector3d level =
      LevelVector(calibration.Correct(mag_tesla), RollPitchFromGravity(accel_mps2));
  return MagneticYawEnu(level.x(), level.y());
}

}  // namespace nav::solvers
