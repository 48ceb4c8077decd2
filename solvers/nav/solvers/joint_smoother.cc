#include "nav/solvers/joint_smoother.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/signal/signal.h"
#include "nav/solvers/accel_bias_factors.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/initial_yaw.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/joint_state_factors.h"
#include "nav/solvers/mag_error_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/yaw_smoother_factors.h"

namespace nav::solvers {
namespace {

void CheckInput(const JointSmootherInput& input, const JointSmootherOptions& options) {
  const std::size_t n = input.time_s.size();
  if (n < 2) throw Error("joint smoother needs at least 2 IMU samples");
  if (input.gyro_z_radps.size() != n || input.forward_accel_mps2.size() != n ||
      input.mag_yaw_enu_rad.size() != n ||
      (!input.stationary.empty() && input.stationary.size() != n)) {
    throw Error("joint smoother: the IMU series differ in length");
  }
  for (const auto* series : {&input.lateral_accel_mps2, &input.gyro_x_radps, &input.gyro_y_radps}) {
    if (!series->empty() && series->size() != n) {
      throw Error(
          "joint smoother: an optional IMU series (lateral accel, gyro x/y) differs in length");
    }
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(input.time_s[k] > input.time_s[k - 1])) {
      throw Error("joint smoother: IMU times must increase (sample " + std::to_string(k) + ")");
    }
  }
  if (options.keyframe_stride < 1) throw Error("keyframe stride must be at least 1");
  RequirePositive(options.motion_noise_density_m_per_sqrt_s, "motion model noise density");
  RequirePositive(options.gyro_bias_prior_sigma_radps, "gyro bias prior sigma");
  RequirePositive(options.accel_bias_prior_sigma_mps2, "accel bias prior sigma");
  RequirePositive(options.gps_sigma_m, "GPS sigma");
  RequirePositive(options.zero_speed_sigma_mps, "zero-speed sigma");
  RequirePositive(options.gravity_mps2, "gravity");
  RequirePositive(options.lateral_accel_noise_density_mps2_per_sqrt_hz,
                  "lateral accel noise density");
  RequirePositive(options.tilt_gyro_noise_density_radps_per_sqrt_hz, "tilt gyro noise density");
  RequirePositive(options.road_tilt_sigma_rad, "road tilt sigma");
  RequirePositive(options.lever_arm_prior_sigma_m, "lever arm prior sigma");
  RequirePositive(options.mount_yaw_prior_sigma_rad, "mounting yaw prior sigma");
  RequirePositive(options.lateral_bias_prior_sigma_mps2, "lateral bias prior sigma");
  RequirePositive(options.tilt_gyro_bias_prior_sigma_radps, "tilt gyro bias prior sigma");
  RequirePositive(options.gps_delay_prior_sigma_s, "GPS delay prior sigma");
  RequirePositive(options.mag_tilt_gain_prior_sigma, "magnetic tilt gain prior sigma");
  RequirePositive(options.gyro_scale_prior_sigma, "gyro scale prior sigma");
  RequirePositive(options.mag_deviation_prior_sigma_rad, "magnetic deviation prior sigma");
  CheckMagErrorModel(options.mag_error);
  if (options.position_covariance_stride < 0) {
    throw Error("position covariance stride must be 0 (none) or positive");
  }
  if (options.position_covariance_max_blocks < 1) {
    throw Error("position covariance max blocks must be at least 1");
  }
}

bool InWindows(double time_s, const std::vector<TimeWindow>& windows) {
  return std::any_of(windows.begin(), windows.end(),
                     [&](const TimeWindow& w) { return time_s >= w.start_s && time_s <= w.end_s; });
}

bool InOutage(double time_s, const JointSmootherOptions& options) {
  return options.gps_mode == GpsMode::kOutages && InWindows(time_s, options.outages);
}

// Index i of the keyframe interval [t_i, t_{i+1}) holding t, or npos outside.
std::size_t IntervalOf(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  if (it == times.begin() || it == times.end()) return std::string::npos;
  return static_cast<std::size_t>(it - times.begin()) - 1;
}

// Marginal covariances (SPARSE_QR on the Jacobian) of the global blocks and of the given position
// blocks (2x2; zero for a held position). Returns "" on success, else a message naming
// the globals without information (a Jacobian column of zero norm) or, when each has some, saying
// that they are not separable.
std::string ComputeCovariances(ceres::Problem* problem, int threads,
                               const std::vector<const double*>& globals,
                               const std::vector<std::string>& names,
                               const std::vector<const double*>& positions,
                               std::vector<Eigen::MatrixXd>* global_covariance,
                               std::vector<Eigen::Matrix2d>* position_covariance) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  covariance_options.num_threads = std::max(1, threads);
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (const double* block : globals) pairs.emplace_back(block, block);
  for (const double* block : positions) {
    if (!problem->IsParameterBlockConstant(const_cast<double*>(block))) {
      pairs.emplace_back(block, block);
    }
  }
  if (covariance.Compute(pairs, problem)) {
    for (const double* block : globals) {
      const int size = problem->ParameterBlockTangentSize(block);
      Eigen::MatrixXd c(size, size);
      covariance.GetCovarianceBlockInTangentSpace(block, block, c.data());
      global_covariance->push_back(c);
    }
    // The positions have no manifold (tangent = ambient); a held one (no GPS) has none.
    for (const double* block : positions) {
      Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
      if (!problem->IsParameterBlockConstant(const_cast<double*>(block))) {
        covariance.GetCovarianceBlockInTangentSpace(block, block, c.data());
      }
      position_covariance->push_back(c);
    }
    return "";
  }
  // Which globals carry no information at all: their Jacobian columns.
  ceres::Problem::EvaluateOptions evaluate;
  for (const double* block : globals)
    evaluate.parameter_blocks.push_back(const_cast<double*>(block));
  ceres::CRSMatrix jacobian;
  std::vector<std::string> empty;
  if (!evaluate.parameter_blocks.empty() &&
      problem->Evaluate(evaluate, nullptr, nullptr, nullptr, &jacobian)) {
    std::vector<double> norm(static_cast<std::size_t>(jacobian.num_cols), 0.0);
    for (std::size_t v = 0; v < jacobian.values.size(); ++v) {
      norm[static_cast<std::size_t>(jacobian.cols[v])] += jacobian.values[v] * jacobian.values[v];
    }
    int column = 0;
    for (std::size_t b = 0; b < globals.size(); ++b) {
      const int size = problem->ParameterBlockTangentSize(globals[b]);
      bool none = true;
      for (int j = 0; j < size; ++j)
        none = none && norm[static_cast<std::size_t>(column + j)] < 1e-20;
      if (none) empty.push_back(names[b]);
      column += size;
    }
  }
  const std::string list = Join(empty.empty() ? names : empty);
  return empty.empty()
             ? "joint smoother covariance not computed: the Jacobian is rank-deficient (a "
               "combination of the globals " +
                   list + " and the states is not observable)"
             : "joint smoother covariance not computed: the Jacobian is rank-deficient; no "
               "information on: " +
                   list;
}

// ln det(J^T J) over the parameters the problem estimates (the Jacobian at the current values,
// tangent space; columns of held blocks, all zero, left out), by a sparse LDL^T factorisation;
// NaN when J^T J is not positive definite. `cost`: the Ceres cost at the current values or, with
// `model_minimum` (values that were not solved), the minimum of the Gauss-Newton model of the
// cost about them, C(x) - 1/2 g^T (J^T J)^-1 g with g = J^T r the gradient (one evaluation and
// the same factorisation give both): what a solve from x reaches when the problem is nearly
// linear about x.
double LogDetInformation(ceres::Problem* problem, bool model_minimum, double* cost) {
  ceres::CRSMatrix crs;
  std::vector<double> residuals;
  *cost = std::numeric_limits<double>::quiet_NaN();
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), cost, &residuals, nullptr, &crs)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<int> column(static_cast<std::size_t>(crs.num_cols), -1);
  int columns = 0;
  for (const int c : crs.cols) {
    if (column[static_cast<std::size_t>(c)] < 0) column[static_cast<std::size_t>(c)] = columns++;
  }
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int v = crs.rows[static_cast<std::size_t>(r)];
         v < crs.rows[static_cast<std::size_t>(r) + 1]; ++v) {
      const auto k = static_cast<std::size_t>(v);
      entries.emplace_back(r, column[static_cast<std::size_t>(crs.cols[k])], crs.values[k]);
    }
  }
  Eigen::SparseMatrix<double> jacobian(crs.num_rows, columns);
  jacobian.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SparseMatrix<double> information = jacobian.transpose() * jacobian;
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(information);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (model_minimum) {
    const Eigen::VectorXd gradient =
        jacobian.transpose() * Eigen::Map<const Eigen::VectorXd>(
                                   residuals.data(), static_cast<Eigen::Index>(residuals.size()));
    *cost -= 0.5 * gradient.dot(ldlt.solve(gradient));
  }
  return ldlt.vectorD().array().log().sum();
}

// Drive-only magnetometer calibration (estimate_mag_calibration): the raw series and the initial
// guess.
void CheckMagCalibrationInput(const JointSmootherInput& input,
                              const JointSmootherOptions& options) {
  if (!options.estimate_mag_calibration) return;
  if (input.mag_xy_tesla.size() != input.time_s.size()) {
    throw Error(
        "joint smoother: estimating the magnetometer calibration needs the raw horizontal "
        "magnetometer series (mag_xy_tesla) at every IMU sample");
  }
  const MagCalibration2d& initial = options.mag_calibration_initial;
  if (!(initial.field_tesla > 0.0) || !initial.hard_iron_tesla.allFinite()) {
    throw Error(
        "joint smoother: the initial magnetometer calibration needs a positive field magnitude");
  }
  SoftIronShape2d(initial.soft_iron);  // throws unless SPD
  RequirePositive(options.mag_hard_iron_prior_sigma_fraction, "magnetometer hard-iron prior sigma");
  RequirePositive(options.mag_soft_iron_prior_sigma, "magnetometer soft-iron prior sigma");
  RequirePositive(options.mag_hard_iron_tolerance_fraction, "magnetometer hard-iron tolerance");
  RequirePositive(options.mag_soft_iron_tolerance, "magnetometer soft-iron tolerance");
}

// Magnetic yaw of IMU sample k for the initial guess: the input's calibrated yaw, or with
// estimate_mag_calibration the initial calibration applied to the raw sample.
double InitialMagYaw(const JointSmootherInput& input, const JointSmootherOptions& options,
                     std::size_t k) {
  if (!options.estimate_mag_calibration) return input.mag_yaw_enu_rad[k];
  const Eigen::Vector2d& m = input.mag_xy_tesla[k];
  return m.allFinite() ? CalibratedYawEnu(options.mag_calibration_initial, m)
                       : std::numeric_limits<double>::quiet_NaN();
}

// The calibration globals: hard iron c / F0 and the soft-iron shape (a, l21), and the ids of
// their heading factors (for the observability analysis).
struct MagCalibrationBlocks {
  Eigen::Vector2d hard_iron = Eigen::Vector2d::Zero();
  Eigen::Vector2d shape = Eigen::Vector2d::Zero();
  std::vector<ceres::ResidualBlockId> factors;
};

// What the magnetic heading factors alone determine at the solution (the trajectory, tilt and
// tilt gain taken as known): the calibration and the heading offset (when free).
ObservabilityReport MagCalibrationObservability(ceres::Problem& problem,
                                                const JointSmootherOptions& options,
                                                MagCalibrationBlocks& blocks,
                                                double* heading_offset) {
  const double field = options.mag_calibration_initial.field_tesla;
  const double hard = options.mag_hard_iron_tolerance_fraction;
  const double shape = options.mag_soft_iron_tolerance;
  const std::vector<ParameterBlockInfo> infos = {
      {heading_offset, {"heading_offset"}, {0.5 * M_PI / 180.0}, 1.0},
      {blocks.hard_iron.data(), {"mag_hard_iron_x", "mag_hard_iron_y"}, {hard, hard}, field},
      {blocks.shape.data(), {"mag_soft_iron_a", "mag_soft_iron_l21"}, {shape, shape}, 1.0}};
  return AnalyseObservability(problem, infos, blocks.factors);
}

// The estimated calibration into the result; the hard-iron globals from units of F0 to tesla.
void FinishMagCalibration(const JointSmootherOptions& options, const MagCalibrationBlocks& blocks,
                          JointSmootherResult* result) {
  const double field = options.mag_calibration_initial.field_tesla;
  result->mag_calibration.hard_iron_tesla = field * blocks.hard_iron;
  result->mag_calibration.soft_iron = SoftIronFromShape<double, 2>(blocks.shape.data());
  result->mag_calibration.field_tesla = field;
  for (JointGlobalEstimate& e : result->globals) {
    if (e.name.rfind("mag_hard_iron_", 0) != 0) continue;
    e.value *= field;
    e.sigma *= field;
    e.ci95_low *= field;
    e.ci95_high *= field;
  }
}

// Lag-one autocorrelation sum x_k x_{k+1} / sum x_k^2 of a zero-median series (NaN: fewer than 3
// samples or all zero).
double Lag1Correlation(const std::vector<double>& x) {
  double lagged = 0.0, square = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    square += x[k] * x[k];
    if (k + 1 < x.size()) lagged += x[k] * x[k + 1];
  }
  return x.size() >= 3 && square > 0.0 ? lagged / square : std::numeric_limits<double>::quiet_NaN();
}

// GPS error states: gps_bias_sigma_m 0 (off) or positive with a positive correlation time.
bool GpsBiasOn(const JointSmootherOptions& options) {
  if (options.gps_bias_sigma_m == 0.0) return false;
  RequirePositive(options.gps_bias_sigma_m, "GPS bias sigma (0: no GPS error states)");
  RequirePositive(options.gps_bias_tau_s, "GPS bias correlation time");
  return true;
}

// The GPS error states of gps_bias_sigma_m > 0 (JointSmootherOptions): one 2D bias b_j per fix
// of `used` (fixes less than 1 ms apart share one), zero or `start`'s value at first, the prior
// b_0 ~ N(0, sigma_b^2) and the Gauss-Markov factor between consecutive states. `bias` is sized
// here and must not be resized while `problem` uses it; `stamps` gets the states' stamps (input
// clock: fix time + latency), and `log_sigma_sum` the factors' sum of ln sigma over their rows.
// Returns the state of each fix.
std::vector<std::size_t> AddGpsBiasStates(
    ceres::Problem& problem, const std::vector<PlanarGpsFix>& used,
    const JointSmootherOptions& options, const JointSmootherResult* start,
    std::vector<double>* stamps, std::vector<Eigen::Vector2d>* bias, double* log_sigma_sum) {
  constexpr double kSameFixS = 1e-3;
  std::vector<std::size_t> state_of;
  for (const PlanarGpsFix& fix : used) {
    const double stamp = fix.time_s + options.gps_latency_s;
    if (stamps->empty() || stamp - stamps->back() > kSameFixS) stamps->push_back(stamp);
    state_of.push_back(stamps->size() - 1);
  }
  bias->assign(stamps->size(), Eigen::Vector2d::Zero());
  for (std::size_t j = 0; j < stamps->size(); ++j) {
    if (start != nullptr) (*bias)[j] = start->GpsBiasAt((*stamps)[j]);
    if (j == 0) {
      problem.AddResidualBlock(
          GaussianPriorResidual<2>::Create(Eigen::Vector2d::Zero(),
                                           Eigen::Vector2d::Constant(options.gps_bias_sigma_m)),
          nullptr, (*bias)[0].data());
    } else {
      problem.AddResidualBlock(
          GpsBiasProcessResidual::Create((*stamps)[j] - (*stamps)[j - 1], options.gps_bias_sigma_m,
                                         options.gps_bias_tau_s),
          nullptr, (*bias)[j - 1].data(), (*bias)[j].data());
    }
    // Each 2-row factor's ln sigma (the evidence's normaliser): the prior's, then the process'.
    *log_sigma_sum +=
        2.0 * std::log(j == 0 ? options.gps_bias_sigma_m
                              : GpsBiasProcessResidual::Sigma((*stamps)[j] - (*stamps)[j - 1],
                                                              options.gps_bias_sigma_m,
                                                              options.gps_bias_tau_s));
  }
  return state_of;
}
// The factor families of JointSmootherResult::factor_families, in their order.
enum Family : std::uint8_t {
  kMotion,
  kGyro,
  kGyroBiasWalk,
  kAccelBiasWalk,
  kForwardAccel,
  kLateralAccel,
  kTilt,
  kRoadTilt,
  kMagHeading,
  kZeroSpeed,
  kFamilies
};
constexpr const char* kFamilyName[kFamilies] = {
    "motion",        "gyro", "gyro_bias_walk", "accel_bias_walk",  "forward_accel",
    "lateral_accel", "tilt", "road_tilt",      "magnetic_heading", "zero_speed"};
constexpr int kMaxRows = 5;  // IntervalOnStates'
// A residual block's rows: all of one family (a Family), or IntervalOnStates' (motion E, N, gyro,
// gyro and accelerometer bias walks) or AccelerometersOnStates' (forward, lateral).
constexpr std::uint8_t kIntervalRows = kFamilies;
constexpr std::uint8_t kAccelRows = kFamilies + 1;
constexpr Family kIntervalFamily[kMaxRows] = {kMotion, kMotion, kGyro, kGyroBiasWalk,
                                              kAccelBiasWalk};
constexpr Family kAccelFamily[2] = {kForwardAccel, kLateralAccel};

// The factors' residual blocks and their rows' layout; FamilyRms evaluates them at the solution
// (every factor is already whitened: r = (measured - predicted) / sigma), robust losses not
// applied.
class FactorFamilies {
 public:
  void Add(ceres::ResidualBlockId id, std::uint8_t rows) {
    blocks_.push_back(id);
    rows_.push_back(rows);
  }
  std::vector<JointFactorFamily> FamilyRms(const ceres::Problem& problem) const {
    std::vector<double> square(kFamilies, 0.0);
    std::vector<std::size_t> rows(kFamilies, 0);
    double r[kMaxRows];
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      problem.EvaluateResidualBlock(blocks_[b], false, nullptr, r, nullptr);
      const int n = problem.GetCostFunctionForResidualBlock(blocks_[b])->num_residuals();
      for (int k = 0; k < n; ++k) {
        std::uint8_t f = rows_[b];
        if (f == kIntervalRows) f = kIntervalFamily[k];
        if (f == kAccelRows) f = kAccelFamily[k];
        square[f] += r[k] * r[k];
        ++rows[f];
      }
    }
    std::vector<JointFactorFamily> families;
    for (int f = 0; f < kFamilies; ++f) {
      if (rows[f] == 0) continue;
      families.push_back({kFamilyName[f], rows[f], std::sqrt(square[f] / rows[f])});
    }
    return families;
  }

 private:
  std::vector<ceres::ResidualBlockId> blocks_;
  std::vector<std::uint8_t> rows_;
};

// The joint problem owns neither its cost functions nor its losses (the losses are the
// caller's, one per factor family; the cost functions are CostFunctionsOf's): with ownership
// Ceres counts the references of every cost function and loss in a std::map, a node of 48 bytes
// and an O(log n) insertion per residual block, which the problem neither needs nor frees before
// its end. Each cost function here serves exactly one residual block.
ceres::Problem::Options ProblemOwningNothing() {
  ceres::Problem::Options options;
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

// Deletes the cost functions of the problem's residual blocks (one each) at the end of its
// scope; declared after the problem, so it runs before the problem's destructor.
struct CostFunctionsOf {
  explicit CostFunctionsOf(ceres::Problem& p) : problem(p) {}
  CostFunctionsOf(const CostFunctionsOf&) = delete;
  CostFunctionsOf& operator=(const CostFunctionsOf&) = delete;
  ~CostFunctionsOf() {
    std::vector<ceres::ResidualBlockId> blocks;
    problem.GetResidualBlocks(&blocks);
    for (const ceres::ResidualBlockId block : blocks) {
      delete problem.GetCostFunctionForResidualBlock(block);
    }
  }
  ceres::Problem& problem;
};

// The reduced problem of JointSmootherOptions::free_windows: every parameter block held except
// `free` ones. Blocks already constant stay so.
void HoldAllBut(ceres::Problem& problem, const std::vector<double*>& free) {
  std::vector<double*> blocks, kept = free;
  problem.GetParameterBlocks(&blocks);
  std::sort(kept.begin(), kept.end());
  for (double* block : blocks) {
    if (!std::binary_search(kept.begin(), kept.end(), block)) {
      problem.SetParameterBlockConstant(block);
    }
  }
}

JointSmootherResult Smooth(const JointSmootherInput& input, const JointSmootherOptions& options,
                           const JointSmootherResult* start) {
  CheckInput(input, options);
  CheckMagCalibrationInput(input, options);
  const bool gps_bias_on = GpsBiasOn(options);
  const double mag_sigma =
      MagFactorSigma(options.mag_error, options.mag_heading_noise_density_rad_per_sqrt_hz,
                     options.mag_sample_interval_s);
  const std::size_t n = input.time_s.size();
  std::vector<std::size_t> keyframes;
  for (std::size_t k = 0; k < n; k += static_cast<std::size_t>(options.keyframe_stride)) {
    keyframes.push_back(k);
  }
  if (keyframes.back() != n - 1) keyframes.push_back(n - 1);
  const std::size_t count = keyframes.size();

  JointSmootherResult result;
  for (std::size_t index : keyframes) result.keyframe_time_s.push_back(input.time_s[index]);
  result.position_enu_m.assign(count, Eigen::Vector2d::Zero());
  result.yaw_enu_rad.assign(count, 0.0);
  result.speed_mps.assign(count, 0.0);
  result.gyro_bias_radps.assign(count, 0.0);
  result.accel_bias_mps2.assign(count, 0.0);
  result.heading_offset_rad = NormalizeAngle(options.heading_offset_initial_rad);

  // GPS fixes used (mode, outages), at their true times.
  std::vector<PlanarGpsFix> used;
  if (options.gps_mode != GpsMode::kNone) {
    for (PlanarGpsFix fix : input.gps) {
      fix.time_s -= options.gps_latency_s;
      if (!fix.enu_m.allFinite() || InOutage(fix.time_s, options)) continue;
      if (!(fix.hdop > 0.0) || !std::isfinite(fix.hdop)) fix.hdop = 1.0;
      used.push_back(fix);
    }
  }
  std::sort(used.begin(), used.end(),
            [](const PlanarGpsFix& a, const PlanarGpsFix& b) { return a.time_s < b.time_s; });

  // Preintegration per interval: G_i = sum w dt, S_i = sum a dt, W2_i = sum w^2 dt, and the
  // lateral accelerometer and gyro x/y sums; the yaw rate about each keyframe (mean of +-2
  // samples) for dW_i = omega(t_{i+1}) - omega(t_i).
  const bool has_lateral = !input.lateral_accel_mps2.empty();
  const bool tilt_on =
      options.estimate_tilt && !input.gyro_x_radps.empty() && !input.gyro_y_radps.empty();
  std::vector<double> rate_sum(count, 0.0), accel_sum(count, 0.0), interval(count, 0.0);
  std::vector<double> rate_square_sum(count, 0.0), lateral_sum(count, 0.0);
  std::vector<double> roll_rate_sum(count, 0.0), pitch_rate_sum(count, 0.0);
  for (std::size_t i = 0; i + 1 < count; ++i) {
    for (std::size_t k = keyframes[i]; k < keyframes[i + 1]; ++k) {
      const double dt = input.time_s[k + 1] - input.time_s[k];
      rate_sum[i] += input.gyro_z_radps[k] * dt;
      rate_square_sum[i] += input.gyro_z_radps[k] * input.gyro_z_radps[k] * dt;
      accel_sum[i] += input.forward_accel_mps2[k] * dt;
      if (has_lateral) lateral_sum[i] += input.lateral_accel_mps2[k] * dt;
      if (tilt_on) {
        roll_rate_sum[i] += input.gyro_x_radps[k] * dt;
        pitch_rate_sum[i] += input.gyro_y_radps[k] * dt;
      }
    }
    interval[i] = result.keyframe_time_s[i + 1] - result.keyframe_time_s[i];
  }
  std::vector<double> rate_at(count, 0.0);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t lo = keyframes[i] >= 2 ? keyframes[i] - 2 : 0;
    const std::size_t hi = std::min(n - 1, keyframes[i] + 2);
    for (std::size_t k = lo; k <= hi; ++k) rate_at[i] += input.gyro_z_radps[k];
    rate_at[i] /= static_cast<double>(hi - lo + 1);
  }

  // Initial guess: yaw from the magnetometer (else the gyro), speed from consecutive GPS fixes
  // (else the accelerometer, clamped at zero), position from GPS where it is close in time,
  // dead-reckoned elsewhere.
  std::vector<double> gps_times;
  for (const auto& fix : used) gps_times.push_back(fix.time_s);
  auto stationary_at = [&](std::size_t i) {
    return !input.stationary.empty() && input.stationary[keyframes[i]];
  };
  // The yaw: a complementary filter of the gyro and the magnetic yaw (InitialYawGuess: no
  // disturbance burst's jump of more than 180 deg between keyframes, read as a 2 pi winding).
  std::vector<double> mag_at(count);
  for (std::size_t i = 0; i < count; ++i) mag_at[i] = InitialMagYaw(input, options, keyframes[i]);
  result.yaw_enu_rad = InitialYawGuess(mag_at, rate_sum, interval, result.heading_offset_rad);
  for (std::size_t i = 0; i < count; ++i) {
    const double t = result.keyframe_time_s[i];
    const std::size_t g = IntervalOf(gps_times, t);
    const bool gps_near = g != std::string::npos && gps_times[g + 1] - gps_times[g] < 3.0;
    if (gps_near) {
      const double w = (t - gps_times[g]) / (gps_times[g + 1] - gps_times[g]);
      result.position_enu_m[i] = (1.0 - w) * used[g].enu_m + w * used[g + 1].enu_m;
      result.speed_mps[i] =
          (used[g + 1].enu_m - used[g].enu_m).norm() / (gps_times[g + 1] - gps_times[g]);
    } else if (i > 0) {
      result.speed_mps[i] = std::max(result.speed_mps[i - 1] + accel_sum[i - 1], 0.0);
      const double yaw = result.yaw_enu_rad[i - 1];
      result.position_enu_m[i] =
          result.position_enu_m[i - 1] +
          interval[i - 1] * result.speed_mps[i - 1] * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    } else if (!used.empty()) {
      result.position_enu_m[0] = used.front().enu_m;
    }
    if (stationary_at(i)) result.speed_mps[i] = 0.0;
  }

  // Globals and tilt states.
  std::vector<Eigen::Vector2d> tilt(count, Eigen::Vector2d::Zero());
  Eigen::Vector3d geometry(options.lever_arm_initial_m, options.mount_yaw_initial_rad,
                           options.lateral_bias_initial_mps2);            // x_c, mu, b_y
  Eigen::Vector2d mount_tilt = options.mount_tilt_initial_rad;            // pitch, roll
  Eigen::Vector2d tilt_gyro_bias = options.tilt_gyro_bias_initial_radps;  // gyro x, y
  double delay_s = 0.0;
  double mag_tilt_gain = options.mag_tilt_gain_initial;       // tan(inclination)
  double gyro_scale = options.gyro_scale_initial;             // gyro z scale factor s
  Eigen::Vector4d deviation = options.mag_deviation_initial;  // (B, C, D2, E)
  // Magnetometer error model: a disturbance d_i per keyframe (mag_error_factors.h).
  std::vector<double> disturbance(options.mag_error.On() ? count : 0, 0.0);
  if (start != nullptr && start->mag_disturbance_rad.size() == disturbance.size()) {
    disturbance = start->mag_disturbance_rad;
  }

  ceres::Problem problem(ProblemOwningNothing());
  const CostFunctionsOf cost_functions(problem);
  // The problem does not own the losses: every factor of a family shares its family's one.
  const std::unique_ptr<ceres::LossFunction> mag_loss(MakeLoss(options.mag_loss));
  const std::unique_ptr<ceres::LossFunction> gps_loss(MakeLoss(options.gps_loss));
  // Per keyframe a position block p_i = [E, N] and a state block x_i = [yaw, v, b_g, b_a]
  // (joint_state_factors.h), from the initial guess.
  std::vector<Eigen::Vector2d> positions = result.position_enu_m;
  std::vector<JointState> states(count);
  for (std::size_t i = 0; i < count; ++i) {
    states[i] << result.yaw_enu_rad[i], result.speed_mps[i], result.gyro_bias_radps[i],
        result.accel_bias_mps2[i];
  }
  const double g = options.gravity_mps2;
  FactorFamilies families;  // the factors' blocks (not the priors) for factor_families
  // The factors of interval [t_i, t_{i+1}], added after keyframe i's own factors (the loop
  // below): residual blocks in time order, so that each pass of Ceres over the Jacobian and
  // J^T J (evaluation, products, factorisation) sweeps the keyframes once, in memory order
  // (docs/benchmarks-history.md, "2026-12-15 06:00-09:10 UTC: joint smoother growth").
  auto interval_factors = [&](std::size_t i) {
    const double t = interval[i];
    const ceres::ResidualBlockId motion = problem.AddResidualBlock(
        IntervalOnStates::Create(
            {{t, RandomWalkSigma(options.motion_noise_density_m_per_sqrt_s, t, "motion noise")},
             {rate_sum[i], t,
              RandomWalkSigma(options.gyro_noise_density_radps_per_sqrt_hz, t, "gyro noise")},
             {RandomWalkSigma(options.gyro_bias_walk_radps2_per_sqrt_hz, t, "gyro bias walk")},
             {RandomWalkSigma(options.accel_bias_walk_mps3_per_sqrt_hz, t, "accel bias walk")}}),
        nullptr, positions[i].data(), positions[i + 1].data(), states[i].data(),
        states[i + 1].data(), &gyro_scale);
    families.Add(motion, kIntervalRows);
    const ForwardAccelResidual forward{
        accel_sum[i],
        rate_sum[i],
        rate_square_sum[i],
        t,
        g,
        RandomWalkSigma(options.accel_noise_density_mps2_per_sqrt_hz, t, "accel noise")};
    const ceres::ResidualBlockId accel = problem.AddResidualBlock(
        has_lateral
            ? AccelerometersOnStates::Create(
                  forward, {lateral_sum[i], rate_sum[i], rate_at[i + 1] - rate_at[i], t, g,
                            RandomWalkSigma(options.lateral_accel_noise_density_mps2_per_sqrt_hz, t,
                                            "lateral accel noise")})
            : ForwardAccelOnStates::Create(forward),
        nullptr, states[i].data(), states[i + 1].data(), tilt[i].data(), tilt[i + 1].data(),
        geometry.data());
    families.Add(accel, has_lateral ? kAccelRows : std::uint8_t{kForwardAccel});
    if (tilt_on) {
      families.Add(problem.AddResidualBlock(
                       TiltProcessResidual::Create(
                           roll_rate_sum[i], pitch_rate_sum[i], rate_sum[i], t,
                           RandomWalkSigma(options.tilt_gyro_noise_density_radps_per_sqrt_hz, t,
                                           "tilt gyro noise")),
                       nullptr, tilt[i].data(), tilt[i + 1].data(), tilt_gyro_bias.data()),
                   kTilt);
    }
  };
  for (std::size_t i = 0; i < count; ++i) {
    const double mag = options.estimate_mag_calibration ? std::numeric_limits<double>::quiet_NaN()
                                                        : input.mag_yaw_enu_rad[keyframes[i]];
    if (!disturbance.empty()) {
      AddMagDisturbanceFactor(problem, result.keyframe_time_s, options.mag_error, i, &disturbance);
    }
    if (std::isfinite(mag)) {
      families.Add(
          disturbance.empty()
              ? problem.AddResidualBlock(MagTiltedOnState::Create({mag, mag_sigma}), mag_loss.get(),
                                         states[i].data(), &result.heading_offset_rad,
                                         tilt[i].data(), mount_tilt.data(), &mag_tilt_gain)
              : problem.AddResidualBlock(
                    MagTiltedDisturbedOnState::Create({mag, mag_sigma}), mag_loss.get(),
                    states[i].data(), &result.heading_offset_rad, tilt[i].data(), mount_tilt.data(),
                    &mag_tilt_gain, &disturbance[i], deviation.data()),
          kMagHeading);
      ++result.mag_factors;
    }
    if (stationary_at(i)) {
      families.Add(
          problem.AddResidualBlock(ZeroSpeedOnState::Create({options.zero_speed_sigma_mps}),
                                   nullptr, states[i].data()),
          kZeroSpeed);
    }
    if (tilt_on) {
      families.Add(problem.AddResidualBlock(RoadTiltResidual::Create(options.road_tilt_sigma_rad),
                                            nullptr, tilt[i].data(), mount_tilt.data()),
                   kRoadTilt);
    }
    if (i + 1 < count) interval_factors(i);
  }
  // Drive-only magnetometer calibration: the heading factors through the calibration globals,
  // with weak priors about the initial guess.
  MagCalibrationBlocks mag_calibration;
  if (options.estimate_mag_calibration) {
    const MagCalibration2d& initial = options.mag_calibration_initial;
    mag_calibration.hard_iron = initial.hard_iron_tesla / initial.field_tesla;
    mag_calibration.shape = SoftIronShape2d(initial.soft_iron);
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector2d& m = input.mag_xy_tesla[keyframes[i]];
      if (!m.allFinite()) continue;
      const MagHeadingResidualCalibrated heading{m / initial.field_tesla, mag_sigma};
      mag_calibration.factors.push_back(
          disturbance.empty()
              ? problem.AddResidualBlock(
                    MagCalibratedOnState::Create(heading), mag_loss.get(), states[i].data(),
                    &result.heading_offset_rad, tilt[i].data(), mount_tilt.data(), &mag_tilt_gain,
                    mag_calibration.hard_iron.data(), mag_calibration.shape.data())
              : problem.AddResidualBlock(
                    MagCalibratedDisturbedOnState::Create(
                        heading, CalibratedYawEnu(initial, input.mag_xy_tesla[keyframes[i]])),
                    mag_loss.get(), states[i].data(), &result.heading_offset_rad, tilt[i].data(),
                    mount_tilt.data(), &mag_tilt_gain, mag_calibration.hard_iron.data(),
                    mag_calibration.shape.data(), &disturbance[i], deviation.data()));
      families.Add(mag_calibration.factors.back(), kMagHeading);
      ++result.mag_factors;
    }
    if (!mag_calibration.factors.empty()) {
      problem.AddResidualBlock(
          GaussianPriorResidual<2>::Create(
              mag_calibration.hard_iron,
              Eigen::Vector2d::Constant(options.mag_hard_iron_prior_sigma_fraction)),
          nullptr, mag_calibration.hard_iron.data());
      problem.AddResidualBlock(
          GaussianPriorResidual<2>::Create(
              mag_calibration.shape, Eigen::Vector2d::Constant(options.mag_soft_iron_prior_sigma)),
          nullptr, mag_calibration.shape.data());
    }
  }
  std::vector<Eigen::Vector2d> gps_bias;  // GPS error states (gps_bias_sigma_m > 0)
  double gps_log_sigma_sum = 0.0;         // sum of ln sigma over the GPS and GPS-error rows
  const std::vector<std::size_t> gps_bias_of =
      gps_bias_on ? AddGpsBiasStates(problem, used, options, start, &result.gps_bias_stamp_s,
                                     &gps_bias, &gps_log_sigma_sum)
                  : std::vector<std::size_t>();
  for (const auto& fix : used) {
    const std::size_t i = IntervalOf(result.keyframe_time_s, fix.time_s);
    if (i == std::string::npos) continue;
    const double w = (fix.time_s - result.keyframe_time_s[i]) / interval[i];
    const double sigma = options.gps_sigma_m * fix.hdop;
    gps_log_sigma_sum += 2.0 * std::log(sigma);
    if (gps_bias_on) {
      const std::size_t j = gps_bias_of[static_cast<std::size_t>(&fix - used.data())];
      problem.AddResidualBlock(GpsPositionBiasResidual::Create(w, interval[i], fix.enu_m, sigma),
                               gps_loss.get(), positions[i].data(), positions[i + 1].data(),
                               &delay_s, gps_bias[j].data());
    } else if (options.estimate_gps_delay) {
      problem.AddResidualBlock(GpsPositionDelayResidual::Create(w, interval[i], fix.enu_m, sigma),
                               gps_loss.get(), positions[i].data(), positions[i + 1].data(),
                               &delay_s);
    } else {
      problem.AddResidualBlock(GpsPositionResidual::Create(w, fix.enu_m, sigma), gps_loss.get(),
                               positions[i].data(), positions[i + 1].data());
    }
    ++result.gps_factors;
  }
  auto prior1 = [&](double* x, double mean, double sigma) {
    problem.AddResidualBlock(GaussianPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(mean),
                                                              Eigen::Matrix<double, 1, 1>(sigma)),
                             nullptr, x);
  };
  using Scalar = Eigen::Matrix<double, 1, 1>;
  problem.AddResidualBlock(
      BiasPriorsOnState::Create({{Scalar(options.gyro_bias_prior_mean_radps),
                                  Scalar(options.gyro_bias_prior_sigma_radps)},
                                 {Scalar(options.accel_bias_prior_mean_mps2),
                                  Scalar(options.accel_bias_prior_sigma_mps2)}}),
      nullptr, states[0].data());
  problem.AddResidualBlock(
      GaussianPriorResidual<3>::Create(
          Eigen::Vector3d(options.lever_arm_initial_m, 0.0, 0.0),
          Eigen::Vector3d(options.lever_arm_prior_sigma_m, options.mount_yaw_prior_sigma_rad,
                          options.lateral_bias_prior_sigma_mps2)),
      nullptr, geometry.data());
  if (tilt_on) {
    problem.AddResidualBlock(
        GaussianPriorResidual<2>::Create(
            Eigen::Vector2d::Zero(),
            Eigen::Vector2d::Constant(options.tilt_gyro_bias_prior_sigma_radps)),
        nullptr, tilt_gyro_bias.data());
  }
  // The tilt gain needs the tilt and a heading reference other than the magnetometer (GPS).
  const bool gain_on =
      options.estimate_mag_tilt_gain && tilt_on && result.mag_factors > 0 && result.gps_factors > 0;
  if (result.mag_factors > 0) {
    prior1(&mag_tilt_gain, options.mag_tilt_gain_initial, options.mag_tilt_gain_prior_sigma);
    if (!gain_on) problem.SetParameterBlockConstant(&mag_tilt_gain);
    // Without tilt states the mounting tilt would only act as a magnetometer correction.
    if (!tilt_on) problem.SetParameterBlockConstant(mount_tilt.data());
  }
  if (options.estimate_gps_delay && result.gps_factors > 0) {
    prior1(&delay_s, 0.0, options.gps_delay_prior_sigma_s);
  }
  // The gyro scale needs a heading reference the magnetometer's slow errors do not share (GPS).
  const bool gyro_scale_on =
      options.estimate_gyro_scale && result.gps_factors > 0 && !options.hold_globals;
  if (problem.HasParameterBlock(&gyro_scale)) {
    if (gyro_scale_on) {
      prior1(&gyro_scale, options.gyro_scale_initial, options.gyro_scale_prior_sigma);
    } else {
      problem.SetParameterBlockConstant(&gyro_scale);
    }
  }
  // The deviation curve, like the heading offset, needs GPS.
  const bool deviation_on = problem.HasParameterBlock(deviation.data()) &&
                            options.estimate_mag_deviation && result.gps_factors > 0 &&
                            !options.hold_globals;
  if (deviation_on) {
    problem.AddResidualBlock(GaussianPriorResidual<4>::Create(
                                 options.mag_deviation_initial,
                                 Eigen::Vector4d::Constant(options.mag_deviation_prior_sigma_rad)),
                             nullptr, deviation.data());
  } else if (problem.HasParameterBlock(deviation.data())) {
    problem.SetParameterBlockConstant(deviation.data());
  }
  // The GPS error factors carry the time offset; held at 0 when it is not estimated.
  if (!options.estimate_gps_delay && problem.HasParameterBlock(&delay_s)) {
    problem.SetParameterBlockConstant(&delay_s);
  }
  // Without GPS the position origin is not observable (p_0 held), nor, without the magnetometer
  // either, the initial yaw (held by x_0's manifold).
  const bool position0_held = result.gps_factors == 0;
  const bool yaw0_held = result.mag_factors == 0 && result.gps_factors == 0;
  if (position0_held) problem.SetParameterBlockConstant(positions[0].data());
  if (yaw0_held) {
    problem.SetManifold(states[0].data(), new ceres::SubsetManifold(kStateSize, {kStateYaw}));
  }
  for (std::size_t i = 0; i < count && !tilt_on; ++i) {
    problem.SetParameterBlockConstant(tilt[i].data());
  }
  if (result.mag_factors > 0) {
    problem.SetManifold(&result.heading_offset_rad, AngleManifold::Create());
  }
  // The geometry needs the lateral accelerometer and, for x_c and the lateral bias to be told
  // apart from the speed, GPS.
  const bool geometry_on = options.estimate_geometry && has_lateral && result.gps_factors > 0;
  if (!geometry_on) problem.SetParameterBlockConstant(geometry.data());
  if (result.gps_factors == 0) {
    // Without GPS the heading offset is not observable either: hold it.
    if (result.mag_factors > 0) problem.SetParameterBlockConstant(&result.heading_offset_rad);
  }
  const bool held = options.hold_globals;
  if (held) {
    for (double* block : {&result.heading_offset_rad, geometry.data(), mount_tilt.data(),
                          tilt_gyro_bias.data(), &delay_s, &mag_tilt_gain,
                          mag_calibration.hard_iron.data(), mag_calibration.shape.data()}) {
      if (problem.HasParameterBlock(block)) problem.SetParameterBlockConstant(block);
    }
  }
  if (start != nullptr) {
    // Warm start: the free blocks at the earlier solve's values (copied into the blocks).
    if (start->keyframe_time_s != result.keyframe_time_s) {
      throw Error("joint smoother: the warm start is a solve of other keyframes");
    }
    auto set_free = [&problem](double* block, std::initializer_list<double> values) {
      if (!problem.HasParameterBlock(block) || problem.IsParameterBlockConstant(block)) return;
      std::copy(values.begin(), values.end(), block);
    };
    for (std::size_t i = 0; i < count; ++i) {
      if (i > 0 || !position0_held) positions[i] = start->position_enu_m[i];
      if (i > 0 || !yaw0_held) states[i](kStateYaw) = start->yaw_enu_rad[i];
      states[i].tail<kStateSize - 1>() << start->speed_mps[i], start->gyro_bias_radps[i],
          start->accel_bias_mps2[i];
      if (i < start->pitch_rad.size()) {
        set_free(tilt[i].data(), {start->pitch_rad[i], start->roll_rad[i]});
      }
    }
    set_free(&result.heading_offset_rad, {start->heading_offset_rad});
    set_free(geometry.data(),
             {start->lever_arm_m, start->mount_yaw_rad, start->lateral_accel_bias_mps2});
    set_free(mount_tilt.data(), {start->mount_pitch_rad, start->mount_roll_rad});
    set_free(tilt_gyro_bias.data(), {start->gyro_x_bias_radps, start->gyro_y_bias_radps});
    set_free(&delay_s, {start->gps_latency_s - options.gps_latency_s});
    set_free(&mag_tilt_gain, {start->mag_tilt_gain});
    set_free(&gyro_scale, {start->gyro_scale});
    const Eigen::Vector4d& c = start->mag_deviation;
    set_free(deviation.data(), {c[0], c[1], c[2], c[3]});
    if (options.estimate_mag_calibration && start->mag_calibration.field_tesla > 0.0) {
      const Eigen::Vector2d hard =
          start->mag_calibration.hard_iron_tesla / options.mag_calibration_initial.field_tesla;
      const Eigen::Vector2d shape = SoftIronShape2d(start->mag_calibration.soft_iron);
      set_free(mag_calibration.hard_iron.data(), {hard.x(), hard.y()});
      set_free(mag_calibration.shape.data(), {shape.x(), shape.y()});
    }
  }
  if (!options.free_windows.empty()) {
    if (start == nullptr) throw Error("joint smoother: free windows need a warm start");
    std::vector<double*> free;
    for (std::size_t i = 0; i < count; ++i) {
      if (!InWindows(result.keyframe_time_s[i], options.free_windows)) continue;
      free.insert(free.end(), {positions[i].data(), states[i].data(), tilt[i].data()});
    }
    for (Eigen::Vector2d& b : gps_bias) free.push_back(b.data());
    HoldAllBut(problem, free);
  }
  if (options.solve) ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (options.solve && !result.summary.IsSolutionUsable()) {
    throw Error("joint smoother failed: " + result.summary.message);
  }
  if (options.compute_gps_log_evidence) {
    double cost = 0.0;
    // Not solved (solve off): the Gauss-Newton model's minimum about the warm start.
    const double log_det = LogDetInformation(&problem, !options.solve, &cost);
    result.gps_log_evidence = -cost - 0.5 * log_det - gps_log_sigma_sum;
  }

  for (std::size_t i = 0; i < count; ++i) {
    result.position_enu_m[i] = positions[i];
    result.yaw_enu_rad[i] = NormalizeAngle(states[i](kStateYaw));
    result.speed_mps[i] = states[i](kStateSpeed);
    result.gyro_bias_radps[i] = states[i](kStateGyroBias);
    result.accel_bias_mps2[i] = states[i](kStateAccelBias);
  }
  for (const auto& x : tilt) {
    result.pitch_rad.push_back(x.x());
    result.roll_rad.push_back(x.y());
  }
  result.heading_offset_rad = NormalizeAngle(result.heading_offset_rad);
  result.lever_arm_m = geometry.x();
  result.mount_yaw_rad = geometry.y();
  result.lateral_accel_bias_mps2 = geometry.z();
  result.mount_pitch_rad = mount_tilt.x();
  result.mount_roll_rad = mount_tilt.y();
  result.gyro_x_bias_radps = tilt_gyro_bias.x();
  result.gyro_y_bias_radps = tilt_gyro_bias.y();
  result.gps_latency_s = options.gps_latency_s + delay_s;
  result.mag_tilt_gain = mag_tilt_gain;
  result.gyro_scale = gyro_scale;
  result.mag_deviation = deviation;
  result.mag_error = options.mag_error;
  result.mag_disturbance_rad = disturbance;
  result.gps_bias_enu_m = gps_bias;
  result.gps_bias_tau_s = options.gps_bias_tau_s;
  result.factor_families = families.FamilyRms(problem);

  // Globals in a fixed order; the block, the index in it and whether it was estimated.
  struct GlobalSlot {
    const char* name;
    const char* unit;
    double* block;
    int index;
    bool estimated;
  };
  std::vector<GlobalSlot> slots = {
      {"heading_offset", "rad", &result.heading_offset_rad, 0,
       !held && result.mag_factors > 0 && result.gps_factors > 0},
      {"lever_arm_x_c", "m", geometry.data(), 0, !held && geometry_on},
      {"mount_yaw", "rad", geometry.data(), 1, !held && geometry_on},
      {"lateral_accel_bias", "m/s^2", geometry.data(), 2, !held && geometry_on},
      {"mount_pitch", "rad", mount_tilt.data(), 0, !held && tilt_on},
      {"mount_roll", "rad", mount_tilt.data(), 1, !held && tilt_on},
      {"gyro_x_bias", "rad/s", tilt_gyro_bias.data(), 0, !held && tilt_on},
      {"gyro_y_bias", "rad/s", tilt_gyro_bias.data(), 1, !held && tilt_on},
      {"gps_latency", "s", &delay_s, 0,
       !held && options.estimate_gps_delay && result.gps_factors > 0},
      {"mag_tilt_gain", "-", &mag_tilt_gain, 0, !held && gain_on},
      {"gyro_z_scale", "-", &gyro_scale, 0,
       gyro_scale_on && problem.HasParameterBlock(&gyro_scale)},
      {"mag_deviation_b", "rad", deviation.data(), 0, deviation_on},
      {"mag_deviation_c", "rad", deviation.data(), 1, deviation_on},
      {"mag_deviation_d", "rad", deviation.data(), 2, deviation_on},
      {"mag_deviation_e", "rad", deviation.data(), 3, deviation_on}};
  const bool mag_calibration_on = !mag_calibration.factors.empty();
  if (mag_calibration_on) {
    slots.push_back({"mag_hard_iron_x", "T", mag_calibration.hard_iron.data(), 0, !held});
    slots.push_back({"mag_hard_iron_y", "T", mag_calibration.hard_iron.data(), 1, !held});
    slots.push_back({"mag_soft_iron_a", "-", mag_calibration.shape.data(), 0, !held});
    slots.push_back({"mag_soft_iron_l21", "-", mag_calibration.shape.data(), 1, !held});
  }
  for (const auto& slot : slots) {
    JointGlobalEstimate e;
    e.name = slot.name;
    e.unit = slot.unit;
    e.value = slot.block[slot.index] + (slot.block == &delay_s ? options.gps_latency_s : 0.0);
    e.sigma = std::numeric_limits<double>::quiet_NaN();
    e.ci95_low = e.ci95_high = e.sigma;
    e.estimated = slot.estimated;
    result.globals.push_back(e);
  }
  if (options.compute_covariance) {
    std::vector<const double*> global_blocks;
    for (const auto& slot : slots) {
      if (slot.estimated && std::find(global_blocks.begin(), global_blocks.end(), slot.block) ==
                                global_blocks.end()) {
        global_blocks.push_back(slot.block);
      }
    }
    std::vector<const double*> position_blocks;
    if (options.position_covariance_stride > 0) {
      const auto max_blocks = static_cast<std::size_t>(options.position_covariance_max_blocks);
      const auto stride = std::max(static_cast<std::size_t>(options.position_covariance_stride),
                                   (count + max_blocks - 1) / max_blocks);
      for (std::size_t i = 0; i < count; i += stride) {
        result.covariance_keyframes.push_back(i);
        position_blocks.push_back(positions[i].data());
      }
    }
    std::vector<std::string> global_names;
    for (const double* block : global_blocks) {
      std::string names;
      for (const auto& slot : slots) {
        if (slot.block == block) names += (names.empty() ? "" : "/") + std::string(slot.name);
      }
      global_names.push_back(names);
    }
    std::vector<Eigen::MatrixXd> global_covariance;
    result.covariance_message =
        ComputeCovariances(&problem, options.solver.threads, global_blocks, global_names,
                           position_blocks, &global_covariance, &result.position_covariance_m2);
    if (!result.covariance_message.empty()) result.covariance_keyframes.clear();
    for (std::size_t b = 0; b < global_covariance.size(); ++b) {
      for (std::size_t s = 0; s < slots.size(); ++s) {
        if (slots[s].block != global_blocks[b]) continue;
        JointGlobalEstimate& e = result.globals[s];
        e.sigma = std::sqrt(std::max(global_covariance[b](slots[s].index, slots[s].index), 0.0));
        e.ci95_low = e.value - 1.96 * e.sigma;
        e.ci95_high = e.value + 1.96 * e.sigma;
      }
    }
  }
  if (mag_calibration_on) {
    FinishMagCalibration(options, mag_calibration, &result);
    if (!held) {
      result.mag_observability = MagCalibrationObservability(problem, options, mag_calibration,
                                                             &result.heading_offset_rad);
    }
  }
  std::vector<double> mag_residual;
  result.mag_heading_residual_rad.assign(count, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < count; ++i) {
    const double mag =
        mag_calibration_on && input.mag_xy_tesla[keyframes[i]].allFinite()
            ? CalibratedYawEnu(result.mag_calibration, input.mag_xy_tesla[keyframes[i]])
            : input.mag_yaw_enu_rad[keyframes[i]];
    if (std::isfinite(mag)) {
      // With the error model the deviation curve is part of the calibration, not of the error.
      const double curve = disturbance.empty() ? 0.0 : HeadingDeviation(deviation.data(), mag);
      mag_residual.push_back(
          NormalizeAngle(result.yaw_enu_rad[i] - mag - result.heading_offset_rad - curve));
      result.mag_heading_residual_rad[i] = mag_residual.back();
    }
  }
  if (!mag_residual.empty()) {
    const double median = signal::Median(mag_residual);
    for (double& r : mag_residual) r -= median;
    result.mag_heading_scatter_rad = signal::Rms(mag_residual);
    result.mag_heading_lag1_correlation = Lag1Correlation(mag_residual);
  }
  return result;
}

}  // namespace

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options) {
  return Smooth(input, options, nullptr);
}

JointSmootherResult SmoothDrive(const JointSmootherInput& input,
                                const JointSmootherOptions& options,
                                const JointSmootherResult& start) {
  return Smooth(input, options, &start);
}

JointSmootherOptions WithGlobalsHeld(JointSmootherOptions options,
                                     const JointSmootherResult& learned) {
  options.heading_offset_initial_rad = learned.heading_offset_rad;
  options.lever_arm_initial_m = learned.lever_arm_m;
  options.mount_yaw_initial_rad = learned.mount_yaw_rad;
  options.lateral_bias_initial_mps2 = learned.lateral_accel_bias_mps2;
  options.mount_tilt_initial_rad = {learned.mount_pitch_rad, learned.mount_roll_rad};
  options.tilt_gyro_bias_initial_radps = {learned.gyro_x_bias_radps, learned.gyro_y_bias_radps};
  options.gps_latency_s = learned.gps_latency_s;
  options.estimate_gps_delay = false;
  options.mag_tilt_gain_initial = learned.mag_tilt_gain;
  options.gyro_scale_initial = learned.gyro_scale;
  options.mag_deviation_initial = learned.mag_deviation;
  options.hold_globals = true;
  if (options.estimate_mag_calibration && learned.mag_calibration.field_tesla > 0.0) {
    options.mag_calibration_initial = learned.mag_calibration;
  }
  if (learned.mag_error.On()) {
    options.mag_error = learned.mag_error;  // the magnetometer keeps its learned weight
  } else if (std::isfinite(learned.mag_heading_scatter_rad)) {
    options.mag_heading_noise_density_rad_per_sqrt_hz =
        std::max(options.mag_heading_noise_density_rad_per_sqrt_hz,
                 learned.mag_heading_scatter_rad * std::sqrt(options.mag_sample_interval_s));
  }
  return options;
}

Eigen::Vector2d JointSmootherResult::PositionAt(double time_s) const {
  if (keyframe_time_s.empty())
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const std::size_t i = IntervalOf(keyframe_time_s, time_s);
  if (i == std::string::npos) {
    return time_s < keyframe_time_s.front() ? position_enu_m.front() : position_enu_m.back();
  }
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return (1.0 - w) * position_enu_m[i] + w * position_enu_m[i + 1];
}

Eigen::Vector2d JointSmootherResult::PositionReportedAt(double fix_stamp_s) const {
  return PositionAt(fix_stamp_s - gps_latency_s);
}

Eigen::Vector2d JointSmootherResult::GpsBiasAt(double fix_stamp_s) const {
  if (gps_bias_stamp_s.empty()) return Eigen::Vector2d::Zero();
  const std::size_t j = IntervalOf(gps_bias_stamp_s, fix_stamp_s);
  if (j == std::string::npos) {
    const bool before = fix_stamp_s < gps_bias_stamp_s.front();
    const double dt =
        before ? gps_bias_stamp_s.front() - fix_stamp_s : fix_stamp_s - gps_bias_stamp_s.back();
    return std::exp(-dt / gps_bias_tau_s) *
           (before ? gps_bias_enu_m.front() : gps_bias_enu_m.back());
  }
  const double w =
      (fix_stamp_s - gps_bias_stamp_s[j]) / (gps_bias_stamp_s[j + 1] - gps_bias_stamp_s[j]);
  return (1.0 - w) * gps_bias_enu_m[j] + w * gps_bias_enu_m[j + 1];
}

Eigen::Vector2d JointSmootherResult::GpsReadingAt(double fix_stamp_s) const {
  return PositionReportedAt(fix_stamp_s) + GpsBiasAt(fix_stamp_s);
}

Eigen::Vector2d JointSmootherResult::GpsFixResidual(const PlanarGpsFix& fix) const {
  return GpsReadingAt(fix.time_s) - fix.enu_m;
}

double JointSmootherResult::YawAt(double time_s) const {
  if (keyframe_time_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t i = IntervalOf(keyframe_time_s, time_s);
  if (i == std::string::npos) {
    return time_s < keyframe_time_s.front() ? yaw_enu_rad.front() : yaw_enu_rad.back();
  }
  const double w = (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i]);
  return NormalizeAngle(yaw_enu_rad[i] + w * NormalizeAngle(yaw_enu_rad[i + 1] - yaw_enu_rad[i]));
}

}  // namespace nav::solvers
