// The joint problem's result (joint_problem.h): the states and globals at the solution, the
// globals' and positions' marginal covariances, the GPS error model's evidence, the factor
// families' whitened RMS and the magnetic heading residuals' statistics.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>

#include "nav/core/strings.h"
#include "nav/signal/signal.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/joint_problem.h"

namespace nav::solvers::joint {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxRows = 5;  // IntervalOnStates'
constexpr Family kIntervalFamily[kMaxRows] = {kMotion, kMotion, kGyro, kGyroBiasWalk,
                                              kAccelBiasWalk};
constexpr Family kAccelFamily[2] = {kForwardAccel, kLateralAccel};
constexpr const char* kFamilyName[kFamilies] = {
    "motion",        "gyro", "gyro_bias_walk", "accel_bias_walk",  "forward_accel",
    "lateral_accel", "tilt", "road_tilt",      "magnetic_heading", "zero_speed"};

// The names of the globals without information (a Jacobian column of zero norm).
std::vector<std::string> GlobalsWithoutInformation(ceres::Problem* problem,
                                                   const std::vector<const double*>& globals,
                                                   const std::vector<std::string>& names) {
  ceres::Problem::EvaluateOptions evaluate;
  for (const double* block : globals) {
    evaluate.parameter_blocks.push_back(const_cast<double*>(block));
  }
  ceres::CRSMatrix jacobian;
  std::vector<std::string> empty;
  if (evaluate.parameter_blocks.empty() ||
      !problem->Evaluate(evaluate, nullptr, nullptr, nullptr, &jacobian)) {
    return empty;
  }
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
  return empty;
}

// Marginal covariances (SPARSE_QR on the Jacobian) of the global blocks and of the given position
// blocks (2x2; zero for a held position). Returns "" on success, else a message naming
// the globals without information or, when each has some, saying that they are not separable.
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
  auto free = [problem](const double* block) {
    return !problem->IsParameterBlockConstant(const_cast<double*>(block));
  };
  for (const double* block : globals) pairs.emplace_back(block, block);
  for (const double* block : positions) {
    if (free(block)) pairs.emplace_back(block, block);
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
      if (free(block)) covariance.GetCovarianceBlockInTangentSpace(block, block, c.data());
      position_covariance->push_back(c);
    }
    return "";
  }
  const std::vector<std::string> empty = GlobalsWithoutInformation(problem, globals, names);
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
  *cost = kNaN;
  if (!problem->Evaluate(ceres::Problem::EvaluateOptions(), cost, &residuals, nullptr, &crs)) {
    return kNaN;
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
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return kNaN;
  if (model_minimum) {
    const Eigen::VectorXd gradient =
        jacobian.transpose() * Eigen::Map<const Eigen::VectorXd>(
                                   residuals.data(), static_cast<Eigen::Index>(residuals.size()));
    *cost -= 0.5 * gradient.dot(ldlt.solve(gradient));
  }
  return ldlt.vectorD().array().log().sum();
}

// Lag-one autocorrelation sum x_k x_{k+1} / sum x_k^2 of a zero-median series (NaN: fewer than 3
// samples or all zero).
double Lag1Correlation(const std::vector<double>& x) {
  double lagged = 0.0, square = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    square += x[k] * x[k];
    if (k + 1 < x.size()) lagged += x[k] * x[k + 1];
  }
  return x.size() >= 3 && square > 0.0 ? lagged / square : kNaN;
}

}  // namespace

std::vector<JointFactorFamily> FactorFamilies::FamilyRms(const ceres::Problem& problem) const {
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

JointSmootherResult JointProblem::Extract(ceres::Solver::Summary summary) {
  JointSmootherResult result;
  result.summary = std::move(summary);
  if (options_.solve.compute_log_evidence) {
    double cost = 0.0;
    // Not solved (solve.run off): the Gauss-Newton model's minimum about the warm start.
    const double log_det = LogDetInformation(problem_.get(), !options_.solve.run, &cost);
    result.log_evidence = -cost - 0.5 * log_det - evidence_log_sigma_sum_;
  }
  JointBlocks& b = blocks_;
  b.heading_offset_rad = NormalizeAngle(b.heading_offset_rad);
  result.keyframe_time_s = keyframe_time_s_;
  for (std::size_t i = 0; i < b.states.size(); ++i) {
    result.position_enu_m.push_back(b.positions[i]);
    result.yaw_enu_rad.push_back(NormalizeAngle(b.states[i](kStateYaw)));
    result.speed_mps.push_back(b.states[i](kStateSpeed));
    result.gyro_bias_radps.push_back(b.states[i](kStateGyroBias));
    result.accel_bias_mps2.push_back(b.states[i](kStateAccelBias));
    result.pitch_rad.push_back(b.tilt[i].x());
    result.roll_rad.push_back(b.tilt[i].y());
  }
  result.gps_factors = gps_factors_;
  result.mag_factors = mag_factors_;
  result.mag_error = options_.mag.error;
  result.mag_disturbance_rad = b.disturbance;
  result.gps_bias_stamp_s = gps_bias_stamp_s_;
  result.gps_bias_enu_m = b.gps_bias;
  result.gps_bias_tau_s = options_.gps.bias_tau_s;
  result.factor_families = families_.FamilyRms(*problem_);
  result.globals = GlobalsAtSolution();
  if (options_.covariance.compute) ComputeGlobalAndPositionCovariances(&result);
  if (!b.mag_calibration.factors.empty()) {
    FinishMagCalibration(&result);
    if (!options_.solve.hold_globals) result.mag_observability = MagCalibrationObservability();
  }
  MagneticHeadingStatistics(&result);
  return result;
}

// The globals' blocks in JointGlobal's order (the calibration's with its factors only).
std::vector<JointGlobalEstimate> JointProblem::GlobalsAtSolution() {
  JointBlocks& b = blocks_;
  const bool held = options_.solve.hold_globals, gps = gps_factors_ > 0;
  const bool geometry = !held && estimated_.geometry, tilt = !held && estimated_.tilt;
  slots_ = {{&b.heading_offset_rad, 0, !held && mag_factors_ > 0 && gps},
            {b.geometry.data(), 0, geometry},
            {b.geometry.data(), 1, geometry},
            {b.geometry.data(), 2, geometry},
            {b.mount_tilt.data(), 0, tilt},
            {b.mount_tilt.data(), 1, tilt},
            {b.tilt_gyro_bias.data(), 0, tilt},
            {b.tilt_gyro_bias.data(), 1, tilt},
            {&b.delay_s, 0, !held && options_.gps.estimate_delay && gps},
            {&b.mag_tilt_gain, 0, !held && estimated_.gain},
            {&b.gyro_scale, 0, estimated_.gyro_scale},
            {b.deviation.data(), 0, estimated_.deviation},
            {b.deviation.data(), 1, estimated_.deviation},
            {b.deviation.data(), 2, estimated_.deviation},
            {b.deviation.data(), 3, estimated_.deviation}};
  std::vector<JointGlobalEstimate> globals = JointGlobalTable();
  if (!b.mag_calibration.factors.empty()) {
    double* hard = b.mag_calibration.hard_iron.data();
    double* shape = b.mag_calibration.shape.data();
    slots_.insert(slots_.end(),
                  {{hard, 0, !held}, {hard, 1, !held}, {shape, 0, !held}, {shape, 1, !held}});
    globals.push_back({"mag_hard_iron_x", "T"});
    globals.push_back({"mag_hard_iron_y", "T"});
    globals.push_back({"mag_soft_iron_a", "-"});
    globals.push_back({"mag_soft_iron_l21", "-"});
  }
  for (std::size_t s = 0; s < slots_.size(); ++s) {
    JointGlobalEstimate& e = globals[s];
    const GlobalSlot& slot = slots_[s];
    e.value = slot.block[slot.index] + (slot.block == &b.delay_s ? options_.gps.latency_s : 0.0);
    e.sigma = e.ci95_low = e.ci95_high = kNaN;
    e.estimated = slot.estimated;
  }
  return globals;
}

// ComputeCovariances over the estimated globals' blocks (each once) and the positions at every
// stride-th keyframe (the stride widened to at most position_max_blocks), into the result.
void JointProblem::ComputeGlobalAndPositionCovariances(JointSmootherResult* result) {
  std::vector<const double*> global_blocks;
  std::vector<std::string> global_names;
  for (std::size_t s = 0; s < slots_.size(); ++s) {
    const double* block = slots_[s].block;
    if (!slots_[s].estimated) continue;
    const auto at = std::find(global_blocks.begin(), global_blocks.end(), block);
    if (at != global_blocks.end()) continue;
    global_blocks.push_back(block);
    std::string names;
    for (std::size_t o = 0; o < slots_.size(); ++o) {
      if (slots_[o].block == block) names += (names.empty() ? "" : "/") + result->globals[o].name;
    }
    global_names.push_back(names);
  }
  std::vector<const double*> position_blocks;
  const JointCovarianceOptions& c = options_.covariance;
  const std::size_t count = blocks_.positions.size();
  if (c.position_stride > 0) {
    const auto max_blocks = static_cast<std::size_t>(c.position_max_blocks);
    const auto stride = std::max(static_cast<std::size_t>(c.position_stride),
                                 (count + max_blocks - 1) / max_blocks);
    for (std::size_t i = 0; i < count; i += stride) {
      result->covariance_keyframes.push_back(i);
      position_blocks.push_back(blocks_.positions[i].data());
    }
  }
  std::vector<Eigen::MatrixXd> global_covariance;
  result->covariance_message = ComputeCovariances(
      problem_.get(), options_.solve.settings.threads, global_blocks, global_names, position_blocks,
      &global_covariance, &result->position_covariance_m2);
  if (!result->covariance_message.empty()) result->covariance_keyframes.clear();
  for (std::size_t k = 0; k < global_covariance.size(); ++k) {
    for (std::size_t s = 0; s < slots_.size(); ++s) {
      if (slots_[s].block != global_blocks[k]) continue;
      JointGlobalEstimate& e = result->globals[s];
      const int index = slots_[s].index;
      e.sigma = std::sqrt(std::max(global_covariance[k](index, index), 0.0));
      e.ci95_low = e.value - 1.96 * e.sigma;
      e.ci95_high = e.value + 1.96 * e.sigma;
    }
  }
}

// The estimated calibration into the result; the hard-iron globals from units of F0 to tesla.
void JointProblem::FinishMagCalibration(JointSmootherResult* result) const {
  const double field = options_.mag.calibration_initial.field_tesla;
  const MagCalibrationBlocks& blocks = blocks_.mag_calibration;
  result->mag_calibration.hard_iron_tesla = field * blocks.hard_iron;
  result->mag_calibration.soft_iron = SoftIronFromShape<double, 2>(blocks.shape.data());
  result->mag_calibration.field_tesla = field;
  for (JointGlobal g : {JointGlobal::kMagHardIronX, JointGlobal::kMagHardIronY}) {
    JointGlobalEstimate& e = result->GlobalEstimate(g);
    e.value *= field;
    e.sigma *= field;
    e.ci95_low *= field;
    e.ci95_high *= field;
  }
}

// What the magnetic heading factors alone determine at the solution (the trajectory, tilt and
// tilt gain taken as known): the calibration and the heading offset (when free).
ObservabilityReport JointProblem::MagCalibrationObservability() {
  const double field = options_.mag.calibration_initial.field_tesla;
  const double hard = options_.mag.hard_iron_tolerance_fraction;
  const double shape = options_.mag.soft_iron_tolerance;
  MagCalibrationBlocks& blocks = blocks_.mag_calibration;
  const std::vector<ParameterBlockInfo> infos = {
      {&blocks_.heading_offset_rad, {"heading_offset"}, {0.5 * M_PI / 180.0}, 1.0},
      {blocks.hard_iron.data(), {"mag_hard_iron_x", "mag_hard_iron_y"}, {hard, hard}, field},
      {blocks.shape.data(), {"mag_soft_iron_a", "mag_soft_iron_l21"}, {shape, shape}, 1.0}};
  return AnalyseObservability(*problem_, infos, blocks.factors);
}

// The magnetic heading residual wrap(psi_i - psi_mag_i - h - D(psi_mag_i)) per keyframe (the
// deviation curve with the error model only: it is then part of the calibration), its RMS about
// its median and its lag-one autocorrelation.
void JointProblem::MagneticHeadingStatistics(JointSmootherResult* result) const {
  const bool calibrated = !blocks_.mag_calibration.factors.empty();
  const double offset = result->Global(JointGlobal::kHeadingOffset);
  std::vector<double> residual;
  result->mag_heading_residual_rad.assign(keyframes_.size(), kNaN);
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const std::size_t k = keyframes_[i];
    const double mag = calibrated && input_.mag_xy_tesla[k].allFinite()
                           ? CalibratedYawEnu(result->mag_calibration, input_.mag_xy_tesla[k])
                           : input_.mag_yaw_enu_rad[k];
    if (!std::isfinite(mag)) continue;
    const double curve =
        blocks_.disturbance.empty() ? 0.0 : HeadingDeviation(blocks_.deviation.data(), mag);
    residual.push_back(NormalizeAngle(result->yaw_enu_rad[i] - mag - offset - curve));
    result->mag_heading_residual_rad[i] = residual.back();
  }
  if (residual.empty()) return;
  const double median = signal::Median(residual);
  for (double& r : residual) r -= median;
  result->mag_heading_scatter_rad = signal::Rms(residual);
  result->mag_heading_lag1_correlation = Lag1Correlation(residual);
}

}  // namespace nav::solvers::joint
