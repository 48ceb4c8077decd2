#include "nav/solvers/accel_bias.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include <ceres/covariance.h>
#include <ceres/crs_matrix.h>
#include <ceres/problem.h>
#include <Eigen/SparseCore>

#include "nav/core/error.h"
#include "nav/signal/signal.h"
#include "nav/solvers/accel_bias_factors.h"
#include "nav/solvers/priors.h"

namespace nav::solvers {
namespace {

// Bias segment of each IMU sample (kRandomWalk: filled per keyframe interval later).
std::vector<int> SegmentOfSamples(const AccelBiasInput& input, const AccelBiasOptions& options,
                                  BiasModel model) {
  const std::size_t n = input.time_s.size();
  std::vector<int> segment(n, 0);
  for (std::size_t k = 1; k < n; ++k) {
    int next = segment[k - 1];
    if (model == BiasModel::kStops) {
      // A new segment starts where the car leaves a stop.
      if (!input.stationary.empty() && input.stationary[k - 1] && !input.stationary[k]) ++next;
    } else if (model == BiasModel::kFixed) {
      next = static_cast<int>((input.time_s[k] - input.time_s[0]) / options.segment_length_s);
    }
    segment[k] = next;
  }
  return segment;
}

void CheckInput(const AccelBiasInput& input, const PitchGyroInput& gyro,
                const AccelBiasOptions& options) {
  const std::size_t n = input.time_s.size();
  if (n < 2) throw Error("speed/bias problem needs at least 2 IMU samples");
  if (input.forward_accel_mps2.size() != n) {
    throw Error("speed/bias problem: " + std::to_string(input.forward_accel_mps2.size()) +
                " accelerations for " + std::to_string(n) + " times");
  }
  if (!input.stationary.empty() && input.stationary.size() != n) {
    throw Error("speed/bias problem: stationary flags must be empty or one per IMU sample");
  }
  if (gyro.pitch_rate_radps.size() != gyro.yaw_rate_radps.size() ||
      (!gyro.pitch_rate_radps.empty() && gyro.pitch_rate_radps.size() != n)) {
    throw Error("speed/bias problem: pitch and yaw rates must both be empty or one per IMU sample");
  }
  if (!gyro.lateral_accel_mps2.empty() && gyro.lateral_accel_mps2.size() != n) {
    throw Error("speed/bias problem: lateral accelerations must be empty or one per IMU sample");
  }
  if (options.road_pitch && !gyro.pitch_rate_radps.empty()) {
    RequirePositive(options.gravity_mps2, "gravity");
    RequirePositive(options.gyro_noise_density_radps_per_sqrt_hz, "gyro noise density");
    RequirePositive(options.pitch_random_walk_mps2_per_sqrt_s, "road pitch random walk");
    RequirePositive(options.pitch_prior_sigma_mps2, "road pitch prior sigma");
    RequirePositive(options.roll_coupling_prior_sigma, "roll coupling prior sigma");
    RequirePositive(options.mount_yaw_prior_sigma, "mounting yaw prior sigma");
    RequirePositive(options.lever_prior_sigma_m, "lever arm prior sigma");
    RequirePositive(options.roll_gain_prior_sigma, "roll gain prior sigma");
  }
  if (options.estimate_gps_latency) {
    RequirePositive(options.gps_latency_prior_sigma_s, "GPS latency prior sigma");
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(input.time_s[k] > input.time_s[k - 1])) {
      throw Error("speed/bias problem: IMU times must increase (sample " + std::to_string(k) + ")");
    }
  }
  if (options.keyframe_stride < 1) throw Error("keyframe stride must be at least 1");
  if (options.bias_model == BiasModel::kFixed) {
    RequirePositive(options.segment_length_s, "bias segment length");
  }
  RequirePositive(options.bias_prior_sigma_mps2, "bias prior sigma");
  RequirePositive(options.zero_speed_sigma_mps, "zero-speed sigma");
  RequirePositive(options.gps_speed_sigma_mps, "GPS speed sigma");
  RequirePositive(options.non_negative_sigma_mps, "non-negative speed sigma");
  RequirePositive(options.accel_noise_density_mps2_per_sqrt_hz, "accelerometer noise density");
  if (options.bias_model == BiasModel::kRandomWalk) {
    RequirePositive(options.bias_random_walk_mps3_per_sqrt_hz, "bias random walk density");
  }
}

}  // namespace

BiasModel ParseBiasModel(const std::string& name) {
  if (name == "stops") return BiasModel::kStops;
  if (name == "fixed") return BiasModel::kFixed;
  if (name == "random-walk") return BiasModel::kRandomWalk;
  throw Error("unknown bias model '" + name + "': expected stops, fixed or random-walk");
}

std::vector<bool> DetectStationary(const std::vector<double>& time_s,
                                   const std::vector<double>& forward_accel_mps2,
                                   const std::vector<double>& gyro_z_radps, double window_s,
                                   double accel_std_threshold, double gyro_threshold) {
  const std::size_t n = time_s.size();
  if (forward_accel_mps2.size() != n || (!gyro_z_radps.empty() && gyro_z_radps.size() != n)) {
    throw Error("stationary detection: series differ in length");
  }
  RequirePositive(window_s, "stationary window");
  std::vector<bool> stationary(n, false);
  // Running sums over a centred window [t - w/2, t + w/2] (two pointers).
  std::size_t lo = 0, hi = 0;
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    while (hi < n && time_s[hi] <= time_s[k] + window_s / 2) {
      sum += forward_accel_mps2[hi], sum_sq += forward_accel_mps2[hi] * forward_accel_mps2[hi];
      ++hi;
    }
    while (time_s[lo] < time_s[k] - window_s / 2) {
      sum -= forward_accel_mps2[lo], sum_sq -= forward_accel_mps2[lo] * forward_accel_mps2[lo];
      ++lo;
    }
    const double count = static_cast<double>(hi - lo);
    const double variance = std::max(sum_sq / count - (sum / count) * (sum / count), 0.0);
    const bool still_gyro = gyro_z_radps.empty() || std::abs(gyro_z_radps[k]) < gyro_threshold;
    stationary[k] = std::sqrt(variance) < accel_std_threshold && still_gyro;
  }
  return stationary;
}

namespace {

// The posterior of the solved problem's speed states: H = J^T J over every parameter, the speeds
// first, then `others` (in a fixed order: Problem::GetParameterBlocks orders by address, which
// would make the factorisation's rounding differ from run to run) (SpeedPosterior).
std::shared_ptr<const SpeedPosterior> PosteriorOfSpeeds(ceres::Problem& problem,
                                                        std::vector<double>& speed_mps,
                                                        const std::vector<double*>& others) {
  ceres::Problem::EvaluateOptions evaluate;
  for (double& v : speed_mps) evaluate.parameter_blocks.push_back(&v);
  for (double* block : others) {
    if (problem.HasParameterBlock(block)) evaluate.parameter_blocks.push_back(block);
  }
  if (static_cast<int>(evaluate.parameter_blocks.size()) != problem.NumParameterBlocks()) {
    throw Error("speed/bias problem: the posterior misses some of the problem's states");
  }
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(evaluate, nullptr, nullptr, nullptr, &crs)) {
    throw Error("speed/bias problem: the Jacobian could not be evaluated at the solution");
  }
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(crs.values.size());
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k)
      entries.emplace_back(row, crs.cols[k], crs.values[k]);
  }
  Eigen::SparseMatrix<double> jacobian(crs.num_rows, crs.num_cols);
  jacobian.setFromTriplets(entries.begin(), entries.end());
  auto posterior = std::make_shared<SpeedPosterior>();
  posterior->speed_count = static_cast<Eigen::Index>(speed_mps.size());
  posterior->information.compute(Eigen::SparseMatrix<double>(jacobian.transpose() * jacobian));
  if (posterior->information.info() != Eigen::Success) {
    throw Error("speed/bias problem: the information matrix J^T J is singular");
  }
  return posterior;
}

// The blocks of a speed problem that a warm start sets (SolveOnce).
struct SpeedBlocks {
  std::vector<double>* speed_mps;
  std::vector<double>* bias_mps2;
  std::vector<double>* road_gravity_mps2;
  std::vector<double>* pitch_gyro_bias_radps;
  double *roll_coupling, *gps_latency_s, *lever_arm_m, *mount_yaw, *roll_gain;
};

// Warm start: the blocks at an earlier solve's values where that solve has them (same keyframes
// and the same numbers of biases and road states; finite globals); the rest keep the initial
// guess. Throws when the earlier solve is of other keyframes.
void WarmStartSpeedBlocks(const AccelBiasResult& start, const std::vector<double>& keyframe_time_s,
                          const SpeedBlocks& blocks) {
  if (start.keyframe_time_s != keyframe_time_s) {
    throw Error("speed/bias problem: the warm start is a solve of other keyframes");
  }
  // std::copy: the problem holds pointers into these vectors.
  std::copy(start.speed_mps.begin(), start.speed_mps.end(), blocks.speed_mps->begin());
  if (start.biases.size() == blocks.bias_mps2->size()) {
    for (std::size_t j = 0; j < start.biases.size(); ++j) {
      (*blocks.bias_mps2)[j] = start.biases[j].bias_mps2;
    }
  }
  if (start.road_gravity_mps2.size() == blocks.road_gravity_mps2->size()) {
    std::copy(start.road_gravity_mps2.begin(), start.road_gravity_mps2.end(),
              blocks.road_gravity_mps2->begin());
  }
  if (start.pitch_gyro_bias_radps.size() == blocks.pitch_gyro_bias_radps->size()) {
    std::copy(start.pitch_gyro_bias_radps.begin(), start.pitch_gyro_bias_radps.end(),
              blocks.pitch_gyro_bias_radps->begin());
  }
  const auto set = [](double value, double* block) {
    if (std::isfinite(value)) *block = value;
  };
  set(start.roll_coupling, blocks.roll_coupling);
  set(start.gps_latency_s, blocks.gps_latency_s);
  set(start.lever_arm_m, blocks.lever_arm_m);
  set(start.mount_yaw, blocks.mount_yaw);
  set(start.roll_gain, blocks.roll_gain);
}

// One solve's problem: the keyframes, the bias segment of each keyframe interval, the parameter
// blocks and the Ceres problem over them. Ceres holds pointers into the blocks: the object is
// built in place and never copied; the factor families are added in the order SolveOnce calls
// them (the order fixes the solver's rounding).
class SpeedProblem {
 public:
  SpeedProblem(const AccelBiasInput& input, const AccelBiasOptions& options,
               const PitchGyroInput& gyro);
  SpeedProblem(const SpeedProblem&) = delete;
  SpeedProblem& operator=(const SpeedProblem&) = delete;

  void AddProcessFactors();   // per interval: speed (and road pitch) process, gyro still
  void AddPitchPriors();      // road pitch, roll coupling, lever, mount yaw, roll gain, gyro biases
  void AddSpeedFactors();     // zero speed at stops, non-negative speed
  void AddGpsSpeedFactors();  // the GPS speeds and the latency prior
  void AddBiasFactors();      // the bias priors and random walk
  void Solve(const AccelBiasResult* start);
  AccelBiasResult Extract();

 private:
  // Integrals over one keyframe interval (the process factors' S, Y, Z, W, A) and whether the
  // car stands throughout.
  struct IntervalSums {
    double accel = 0.0, pitch = 0.0, yaw = 0.0, yaw_squared = 0.0, yaw_lateral = 0.0;
    bool still = false;
  };
  IntervalSums SumsOver(std::size_t i) const;
  void AddPitchIntervalFactors(std::size_t i, const IntervalSums& sums, double interval,
                               double sigma);
  void ExtractGlobals();
  bool ExtractBiasSegments();  // true: the bias covariance was computed
  void ComposeMessage(bool have_covariance);

  const AccelBiasInput& input_;
  const AccelBiasOptions& options_;
  const PitchGyroInput& gyro_;
  bool pitch_, roll_from_lateral_;
  std::vector<int> sample_segment_, gyro_segment_;
  std::vector<std::size_t> keyframes_;
  std::vector<int> interval_bias_;  // bias block of each keyframe interval
  int bias_count_;
  AccelBiasResult result_;  // keyframe times and the speed blocks
  std::vector<double> bias_, road_, gyro_bias_;
  double mu_ = 0.0, tau_ = 0.0, lever_ = 0.0, mount_yaw_ = 0.0, roll_gain_ = 1.0;
  std::unique_ptr<ceres::LossFunction> gps_loss_;  // outlives the problem's scaled wrappers
  ceres::Problem problem_;
};

SpeedProblem::SpeedProblem(const AccelBiasInput& input, const AccelBiasOptions& options,
                           const PitchGyroInput& gyro)
    : input_(input), options_(options), gyro_(gyro) {
  const std::size_t n = input.time_s.size();
  sample_segment_ = SegmentOfSamples(input, options, options.bias_model);
  // The pitch-gyro bias is pinned at stops: one per stop-to-stop segment.
  pitch_ = options.road_pitch && !gyro.pitch_rate_radps.empty();
  roll_from_lateral_ =
      pitch_ && options.roll_from_lateral_accel && !gyro.lateral_accel_mps2.empty();
  gyro_segment_ = SegmentOfSamples(input, options, BiasModel::kStops);

  // Keyframes: every stride samples and at every segment boundary; the last sample closes.
  keyframes_ = {0};
  for (std::size_t k = 1; k < n; ++k) {
    const bool boundary =
        sample_segment_[k] != sample_segment_[k - 1] || gyro_segment_[k] != gyro_segment_[k - 1];
    if (boundary || k - keyframes_.back() >= static_cast<std::size_t>(options.keyframe_stride) ||
        k == n - 1) {
      keyframes_.push_back(k);
    }
  }
  const std::size_t intervals = keyframes_.size() - 1;
  interval_bias_.resize(intervals);
  for (std::size_t i = 0; i < intervals; ++i) {
    interval_bias_[i] = options.bias_model == BiasModel::kRandomWalk
                            ? static_cast<int>(i)
                            : sample_segment_[keyframes_[i]] - sample_segment_[0];
  }
  bias_count_ = interval_bias_.back() + 1;

  for (std::size_t index : keyframes_) result_.keyframe_time_s.push_back(input.time_s[index]);
  result_.speed_mps.assign(keyframes_.size(), 0.0);
  bias_.assign(bias_count_, 0.0);
  const int gyro_count = gyro_segment_.back() - gyro_segment_.front() + 1;
  road_.assign(pitch_ ? keyframes_.size() : 0, 0.0);
  gyro_bias_.assign(gyro_count, 0.0);
}

SpeedProblem::IntervalSums SpeedProblem::SumsOver(std::size_t i) const {
  IntervalSums sums;
  sums.still = !input_.stationary.empty();
  for (std::size_t k = keyframes_[i]; k < keyframes_[i + 1]; ++k) {
    const double dt = input_.time_s[k + 1] - input_.time_s[k];
    sums.accel += input_.forward_accel_mps2[k] * dt;
    if (pitch_) {
      sums.pitch += gyro_.pitch_rate_radps[k] * dt;
      sums.yaw += gyro_.yaw_rate_radps[k] * dt;
      sums.yaw_squared += gyro_.yaw_rate_radps[k] * gyro_.yaw_rate_radps[k] * dt;
      if (roll_from_lateral_)
        sums.yaw_lateral += gyro_.yaw_rate_radps[k] * gyro_.lateral_accel_mps2[k] * dt;
    }
    sums.still = sums.still && input_.stationary[k];
  }
  return sums;
}

// Process factors; initial speeds by integrating the raw accelerometer (clamped at zero).
void SpeedProblem::AddProcessFactors() {
  std::vector<double>& speed = result_.speed_mps;
  for (std::size_t i = 0; i + 1 < keyframes_.size(); ++i) {
    const IntervalSums sums = SumsOver(i);
    const double interval = result_.keyframe_time_s[i + 1] - result_.keyframe_time_s[i];
    const double sigma =
        RandomWalkSigma(options_.accel_noise_density_mps2_per_sqrt_hz, interval, "accel noise");
    if (!pitch_) {
      problem_.AddResidualBlock(SpeedProcessResidual::Create(sums.accel, interval, sigma), nullptr,
                                &speed[i], &speed[i + 1], &bias_[interval_bias_[i]]);
    } else {
      AddPitchIntervalFactors(i, sums, interval, sigma);
    }
    speed[i + 1] = std::max(speed[i] + sums.accel, 0.0);
  }
}

// The road-pitch process of interval i: the speed process with the grade, the pitch (or pitch
// and bank) process, and the gyro bias where the car stands still throughout.
void SpeedProblem::AddPitchIntervalFactors(std::size_t i, const IntervalSums& sums, double interval,
                                           double sigma) {
  std::vector<double>& speed = result_.speed_mps;
  problem_.AddResidualBlock(
      SpeedPitchProcessResidual::Create(sums.accel, sums.yaw_squared, sums.yaw, interval, sigma),
      nullptr, &speed[i], &speed[i + 1], &bias_[interval_bias_[i]], &road_[i], &road_[i + 1],
      &lever_, &mount_yaw_);
  double* gyro_b = &gyro_bias_[gyro_segment_[keyframes_[i]] - gyro_segment_.front()];
  const double gyro_sigma =
      RandomWalkSigma(options_.gyro_noise_density_radps_per_sqrt_hz, interval, "gyro noise");
  // sigma_p = sqrt((g q_g)^2 + q_p^2) sqrt(T)
  const double pitch_sigma = std::hypot(options_.gravity_mps2 * gyro_sigma,
                                        RandomWalkSigma(options_.pitch_random_walk_mps2_per_sqrt_s,
                                                        interval, "road pitch random walk"));
  if (roll_from_lateral_) {
    // H = (omega_1^2 - omega_0^2) / 2 at the interval's keyframes.
    const std::vector<double>& yaw_rate = gyro_.yaw_rate_radps;
    const double yaw_rate_change =
        0.5 * (yaw_rate[keyframes_[i + 1]] * yaw_rate[keyframes_[i + 1]] -
               yaw_rate[keyframes_[i]] * yaw_rate[keyframes_[i]]);
    problem_.AddResidualBlock(PitchBankProcessResidual::Create(
                                  sums.pitch, sums.yaw, sums.yaw_lateral, sums.yaw_squared,
                                  yaw_rate_change, interval, options_.gravity_mps2, pitch_sigma),
                              nullptr, &road_[i], &road_[i + 1], gyro_b, &mu_, &speed[i],
                              &speed[i + 1], &lever_, &roll_gain_);
  } else {
    problem_.AddResidualBlock(PitchProcessResidual::Create(sums.pitch, sums.yaw, interval,
                                                           options_.gravity_mps2, pitch_sigma),
                              nullptr, &road_[i], &road_[i + 1], gyro_b, &mu_);
  }
  if (sums.still) {
    problem_.AddResidualBlock(GyroStillResidual::Create(sums.pitch, interval, gyro_sigma), nullptr,
                              gyro_b);
  }
}

// Gaussian priors (mean, sigma) on the road-pitch problem's first grade and its globals.
void SpeedProblem::AddPitchPriors() {
  if (!pitch_) return;
  const auto prior = [this](double mean, double sigma, double* block) {
    problem_.AddResidualBlock(GaussianPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(mean),
                                                               Eigen::Matrix<double, 1, 1>(sigma)),
                              nullptr, block);
  };
  prior(0.0, options_.pitch_prior_sigma_mps2, &road_[0]);
  prior(0.0, options_.roll_coupling_prior_sigma, &mu_);
  prior(options_.lever_prior_mean_m, options_.lever_prior_sigma_m, &lever_);
  prior(options_.mount_yaw_prior_mean, options_.mount_yaw_prior_sigma, &mount_yaw_);
  if (roll_from_lateral_) prior(1.0, options_.roll_gain_prior_sigma, &roll_gain_);
  // A weak prior (0.01 rad/s, twenty times the turn-on sigma of a VN-100) for segments
  // without a stop.
  for (double& b : gyro_bias_) prior(0.0, 0.01, &b);
}

// Zero speed at stationary keyframes; non-negative speed.
void SpeedProblem::AddSpeedFactors() {
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    if (!input_.stationary.empty() && input_.stationary[keyframes_[i]]) {
      problem_.AddResidualBlock(ZeroSpeedResidual::Create(options_.zero_speed_sigma_mps), nullptr,
                                &result_.speed_mps[i]);
      result_.speed_mps[i] = 0.0;
    }
    if (options_.non_negative_speed) {
      problem_.AddResidualBlock(NonNegativeSpeedResidual::Create(options_.non_negative_sigma_mps),
                                nullptr, &result_.speed_mps[i]);
    }
  }
}

// GPS speed, interpolated within its keyframe interval; the latency's prior when it is a state.
void SpeedProblem::AddGpsSpeedFactors() {
  const std::vector<double>& time_s = result_.keyframe_time_s;
  std::vector<double>& speed = result_.speed_mps;
  gps_loss_.reset(MakeLoss(options_.gps_loss));
  for (const auto& fix : input_.gps_speed) {
    if (!std::isfinite(fix.speed_mps)) continue;
    const auto it = std::upper_bound(time_s.begin(), time_s.end(), fix.time_s);
    if (it == time_s.begin() || it == time_s.end()) continue;
    const std::size_t i = static_cast<std::size_t>(it - time_s.begin()) - 1;
    const double w = (fix.time_s - time_s[i]) / (time_s[i + 1] - time_s[i]);
    ceres::LossFunction* loss =
        gps_loss_ ? new ceres::ScaledLoss(gps_loss_.get(), 1.0, ceres::DO_NOT_TAKE_OWNERSHIP)
                  : nullptr;
    if (options_.estimate_gps_latency) {
      problem_.AddResidualBlock(GpsSpeedLatencyResidual::Create(
                                    w, time_s[i + 1] - time_s[i], fix.speed_mps,
                                    options_.gps_speed_sigma_mps, options_.gps_speed_unsigned),
                                loss, &speed[i], &speed[i + 1], &tau_);
    } else {
      problem_.AddResidualBlock(
          GpsSpeedResidual::Create(w, fix.speed_mps, options_.gps_speed_sigma_mps,
                                   options_.gps_speed_unsigned),
          loss, &speed[i], &speed[i + 1]);
    }
  }
  if (problem_.HasParameterBlock(&tau_)) {
    problem_.AddResidualBlock(GaussianPriorResidual<1>::Create(
                                  Eigen::Matrix<double, 1, 1>(0.0),
                                  Eigen::Matrix<double, 1, 1>(options_.gps_latency_prior_sigma_s)),
                              nullptr, &tau_);
  }
}

// Bias priors / random walk.
void SpeedProblem::AddBiasFactors() {
  const bool walk = options_.bias_model == BiasModel::kRandomWalk;
  for (int j = 0; j < bias_count_; ++j) {
    if (!walk || j == 0) {
      problem_.AddResidualBlock(GaussianPriorResidual<1>::Create(
                                    Eigen::Matrix<double, 1, 1>(0.0),
                                    Eigen::Matrix<double, 1, 1>(options_.bias_prior_sigma_mps2)),
                                nullptr, &bias_[j]);
    }
    if (walk && j > 0) {
      const double dt = 0.5 * (result_.keyframe_time_s[j + 1] - result_.keyframe_time_s[j - 1]);
      problem_.AddResidualBlock(
          BiasWalkResidual::Create(
              RandomWalkSigma(options_.bias_random_walk_mps3_per_sqrt_hz, dt, "bias random walk")),
          nullptr, &bias_[j - 1], &bias_[j]);
    }
  }
}

void SpeedProblem::Solve(const AccelBiasResult* start) {
  if (start != nullptr) {
    WarmStartSpeedBlocks(*start, result_.keyframe_time_s,
                         {&result_.speed_mps, &bias_, &road_, &gyro_bias_, &mu_, &tau_, &lever_,
                          &mount_yaw_, &roll_gain_});
  }
  ceres::Solve(MakeSolverOptions(options_.solver), &problem_, &result_.summary);
  if (!result_.summary.IsSolutionUsable()) {
    throw Error("speed/bias problem failed: " + result_.summary.message);
  }
}

// The solved result: globals, the speed posterior, the bias segments and the message. Once, last:
// the result is moved out.
AccelBiasResult SpeedProblem::Extract() {
  ExtractGlobals();
  const bool have_covariance = ExtractBiasSegments();
  ComposeMessage(have_covariance);
  return std::move(result_);
}

void SpeedProblem::ExtractGlobals() {
  if (pitch_) {
    result_.road_gravity_mps2 = road_;
    result_.pitch_gyro_bias_radps = gyro_bias_;
    result_.roll_coupling = mu_;
    result_.lever_arm_m = lever_;
    result_.mount_yaw = mount_yaw_;
    if (roll_from_lateral_) result_.roll_gain = roll_gain_;
  }
  if (problem_.HasParameterBlock(&tau_)) result_.gps_latency_s = tau_;
  if (options_.keep_speed_posterior) {
    std::vector<double*> others;
    for (double& b : bias_) others.push_back(&b);
    for (double& p : road_) others.push_back(&p);
    for (double& b : gyro_bias_) others.push_back(&b);
    for (double* global : {&mu_, &tau_, &lever_, &mount_yaw_, &roll_gain_}) {
      others.push_back(global);
    }
    result_.speed_posterior = PosteriorOfSpeeds(problem_, result_.speed_mps, others);
  }
}

// Segments with their posterior sigma (diagonal of the covariance only).
bool SpeedProblem::ExtractBiasSegments() {
  result_.biases.resize(bias_count_);
  std::vector<bool> started(bias_count_, false);
  for (std::size_t i = 0; i < interval_bias_.size(); ++i) {
    BiasSegment& segment = result_.biases[interval_bias_[i]];
    if (!started[interval_bias_[i]]) segment.start_s = result_.keyframe_time_s[i];
    started[interval_bias_[i]] = true;
    segment.end_s = result_.keyframe_time_s[i + 1];
  }
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int j = 0; j < bias_count_; ++j) pairs.emplace_back(&bias_[j], &bias_[j]);
  const bool have_covariance = options_.compute_covariance && covariance.Compute(pairs, &problem_);
  for (int j = 0; j < bias_count_; ++j) {
    BiasSegment& segment = result_.biases[j];
    segment.bias_mps2 = bias_[j];
    double variance = std::numeric_limits<double>::quiet_NaN();
    if (have_covariance) covariance.GetCovarianceBlock(&bias_[j], &bias_[j], &variance);
    segment.sigma_mps2 = std::sqrt(variance);
    // Not determined to the tolerance by stops or GPS (e.g. only a combination of neighbouring
    // segments is, or only the prior).
    segment.observable = !options_.compute_covariance ||
                         (have_covariance && segment.sigma_mps2 <= options_.bias_tolerance_mps2);
    if (!segment.observable) result_.unobservable_segments.push_back(static_cast<std::size_t>(j));
  }
  return have_covariance;
}

// The bias segments' observability and the solved globals.
void SpeedProblem::ComposeMessage(bool have_covariance) {
  if (!options_.compute_covariance) {
    result_.message = "bias covariance not computed (compute_covariance off)";
  } else if (!have_covariance) {
    result_.message = "bias covariance unavailable (rank deficient)";
  } else if (result_.unobservable_segments.empty()) {
    result_.message = "every bias segment is determined by stops or GPS speed";
  } else {
    // With the road-pitch state the data determine bias + g sin(grade) (the speed), and a
    // segment's bias alone only as far as the road's gyro-driven grade changes separate them.
    result_.message = std::to_string(result_.unobservable_segments.size()) + " of " +
                      std::to_string(bias_count_) + " bias segments are not determined to " +
                      std::to_string(options_.bias_tolerance_mps2) + " m/s^2" +
                      (pitch_ ? " apart from the road grade (the speed data fix their sum with "
                                "g sin(grade); the priors split it)"
                              : " (neither a stop nor GPS speed pins them; the prior fills in)");
  }
  result_.gps_speed_sigma_mps = options_.gps_speed_sigma_mps;
  std::ostringstream globals;
  globals << "; GPS speed sigma " << result_.gps_speed_sigma_mps << " m/s";
  if (problem_.HasParameterBlock(&tau_)) globals << ", GPS latency " << tau_ << " s";
  if (pitch_) globals << ", x_c " << lever_ << " m, m " << mount_yaw_ << ", mu " << mu_;
  if (roll_from_lateral_) globals << ", roll gain " << roll_gain_;
  result_.message += globals.str();
}

// One solve of the problem with the options' GPS-speed sigma, from the initial guess or from
// `start` (WarmStartSpeedBlocks).
AccelBiasResult SolveOnce(const AccelBiasInput& input, const AccelBiasOptions& options,
                          const PitchGyroInput& gyro, const AccelBiasResult* start) {
  SpeedProblem problem(input, options, gyro);
  problem.AddProcessFactors();
  problem.AddPitchPriors();
  problem.AddSpeedFactors();
  problem.AddGpsSpeedFactors();
  problem.AddBiasFactors();
  problem.Solve(start);
  return problem.Extract();
}

// 1.4826 median |u(v(t - tau)) - s| over the finite GPS speeds inside the keyframes (NaN: none);
// u(v) = |v| for unsigned speeds.
double RobustGpsSpeedSigma(const AccelBiasInput& input, const AccelBiasOptions& options,
                           const AccelBiasResult& result) {
  const double tau = std::isfinite(result.gps_latency_s) ? result.gps_latency_s : 0.0;
  std::vector<double> residuals;
  for (const auto& fix : input.gps_speed) {
    if (!std::isfinite(fix.speed_mps) || fix.time_s < result.keyframe_time_s.front() ||
        fix.time_s > result.keyframe_time_s.back()) {
      continue;
    }
    const double v = result.SpeedAt(fix.time_s - tau);
    residuals.push_back(GpsComparableSpeed(v, options.gps_speed_unsigned) - fix.speed_mps);
  }
  return signal::RobustSigmaAboutZero(residuals);
}

}  // namespace

AccelBiasResult EstimateSpeedAndBias(const AccelBiasInput& input, const AccelBiasOptions& options,
                                     const PitchGyroInput* pitch_gyro,
                                     const AccelBiasResult* start) {
  const PitchGyroInput no_gyro;
  const PitchGyroInput& gyro = pitch_gyro != nullptr ? *pitch_gyro : no_gyro;
  CheckInput(input, gyro, options);
  if (!options.estimate_gps_speed_sigma || input.gps_speed.empty()) {
    return SolveOnce(input, options, gyro, start);
  }
  RequirePositive(options.gps_speed_sigma_floor_mps, "GPS speed sigma floor");
  AccelBiasOptions first = options;
  first.compute_covariance = false;
  first.keep_speed_posterior = false;
  const AccelBiasResult initial = SolveOnce(input, first, gyro, start);
  const double sigma = RobustGpsSpeedSigma(input, options, initial);
  if (!std::isfinite(sigma)) return SolveOnce(input, options, gyro, &initial);
  AccelBiasOptions second = options;
  second.gps_speed_sigma_mps = std::max(sigma, options.gps_speed_sigma_floor_mps);
  // Warm-started: only the GPS-speed weight changed (from 39 iterations to about 5 on the
  // simulated 1-hour drive).
  return SolveOnce(input, second, gyro, &initial);
}

std::vector<SpeedFix> SpeedsFromFixes(const std::vector<double>& time_s,
                                      const std::vector<Eigen::Vector2d>& enu_m, double max_span_s,
                                      double outlier_distance_m, std::size_t* outlier_fixes) {
  if (time_s.size() != enu_m.size()) throw Error("GPS speeds: times and positions differ in count");
  RequirePositive(max_span_s, "GPS speed span");
  RequirePositive(outlier_distance_m, "GPS outlier distance");
  const std::size_t n = time_s.size();
  // speed(i, j) = |p_j - p_i| / (t_j - t_i) for 0 < t_j - t_i < max_span_s, else NaN.
  const auto speed = [&](std::size_t i, std::size_t j) {
    const double span = time_s[j] - time_s[i];
    return span > 0.0 && span < max_span_s ? (enu_m[j] - enu_m[i]).norm() / span
                                           : std::numeric_limits<double>::quiet_NaN();
  };
  // Distance of p_i from the line of its neighbours at t_i (0 where those span max_span_s or
  // more: the curvature of a turn is not negligible over a gap).
  std::vector<double> deviation(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double skip_span = time_s[i + 1] - time_s[i - 1];
    if (!(skip_span > 0.0 && skip_span < max_span_s)) continue;
    const double w = (time_s[i] - time_s[i - 1]) / skip_span;
    deviation[i] = (enu_m[i] - ((1.0 - w) * enu_m[i - 1] + w * enu_m[i + 1])).norm();
  }
  // An outlier's neighbours deviate by about half its jump: only the local maximum counts.
  std::vector<bool> outlier(n, false);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    outlier[i] = deviation[i] > outlier_distance_m && deviation[i] >= deviation[i - 1] &&
                 deviation[i] >= deviation[i + 1];
  }
  std::vector<SpeedFix> out;
  std::size_t dropped = 0;
  for (std::size_t j = 1; j < n; ++j) {
    if (outlier[j]) {
      ++dropped;
      continue;  // the span (j - 1, j + 1) is added at j + 1
    }
    const std::size_t i = outlier[j - 1] && j >= 2 ? j - 2 : j - 1;
    const double s = speed(i, j);
    if (std::isfinite(s)) out.push_back({0.5 * (time_s[i] + time_s[j]), s});
  }
  if (outlier_fixes != nullptr) *outlier_fixes = dropped;
  return out;
}

namespace {

// SpeedAt's interpolation: v(t) = (1 - w) v_i + w v_{i + 1} (held at the ends: w = 0 there, and
// i + 1 clipped to the last keyframe). Non-empty keyframes.
std::pair<std::size_t, double> Interpolation(const std::vector<double>& keyframe_time_s,
                                             double time_s) {
  const auto it = std::upper_bound(keyframe_time_s.begin(), keyframe_time_s.end(), time_s);
  if (it == keyframe_time_s.begin()) return {0, 0.0};
  if (it == keyframe_time_s.end()) return {keyframe_time_s.size() - 1, 0.0};
  const std::size_t i = static_cast<std::size_t>(it - keyframe_time_s.begin()) - 1;
  return {i, (time_s - keyframe_time_s[i]) / (keyframe_time_s[i + 1] - keyframe_time_s[i])};
}

}  // namespace

double AccelBiasResult::SpeedAt(double time_s) const {
  if (keyframe_time_s.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto [i, w] = Interpolation(keyframe_time_s, time_s);
  return w == 0.0 ? speed_mps[i] : (1.0 - w) * speed_mps[i] + w * speed_mps[i + 1];
}

Eigen::MatrixXd SpeedPosterior::Covariance(const Eigen::MatrixXd& g) const {
  if (g.rows() != speed_count) {
    throw Error("speed posterior: " + std::to_string(g.rows()) + " sensitivities for " +
                std::to_string(speed_count) + " speed states");
  }
  // z = H^-1 G (G: g on the speed columns, 0 elsewhere); G^T z = g^T z_v.
  Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(information.rows(), g.cols());
  padded.topRows(speed_count) = g;
  const Eigen::MatrixXd z = information.solve(padded);
  return g.transpose() * z.topRows(speed_count);
}

Eigen::MatrixXd AccelBiasResult::SpeedCovarianceAlong(const std::vector<double>& time_s,
                                                      const Eigen::MatrixXd& weight) const {
  if (!speed_posterior) throw Error("speed posterior not kept (keep_speed_posterior off)");
  if (weight.rows() != static_cast<Eigen::Index>(time_s.size())) {
    throw Error("speed covariance: " + std::to_string(weight.rows()) + " weight rows for " +
                std::to_string(time_s.size()) + " times");
  }
  // W_v(j, c) = sum_k weight(k, c) phi_j(t_k)
  Eigen::MatrixXd keyframe_weight =
      Eigen::MatrixXd::Zero(speed_posterior->speed_count, weight.cols());
  for (std::size_t k = 0; k < time_s.size(); ++k) {
    const auto [i, w] = Interpolation(keyframe_time_s, time_s[k]);
    const Eigen::Index row = static_cast<Eigen::Index>(k);
    keyframe_weight.row(static_cast<Eigen::Index>(i)) += (1.0 - w) * weight.row(row);
    if (w != 0.0) keyframe_weight.row(static_cast<Eigen::Index>(i + 1)) += w * weight.row(row);
  }
  return speed_posterior->Covariance(keyframe_weight);
}

double AccelBiasResult::BiasAt(double time_s) const {
  for (const auto& segment : biases) {
    if (time_s >= segment.start_s && time_s < segment.end_s) return segment.bias_mps2;
  }
  return biases.empty() ? std::numeric_limits<double>::quiet_NaN() : biases.back().bias_mps2;
}

}  // namespace nav::solvers
