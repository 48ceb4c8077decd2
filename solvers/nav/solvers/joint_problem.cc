// The joint problem's keyframes, preintegration, initial guess, held parameters, warm start and
// solve (joint_problem.h).
#include "nav/solvers/joint_problem.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

#include <ceres/manifold.h>
#include <ceres/solver.h>

#include "nav/core/error.h"
#include "nav/solvers/angle.h"
#include "nav/solvers/initial_yaw.h"
#include "nav/solvers/mag_error_factors.h"

namespace nav::solvers::joint {
namespace {

bool InOutage(double time_s, const JointSmootherOptions& options) {
  return options.solve.gps_mode == GpsMode::kOutages && InWindows(time_s, options.solve.outages);
}

// The GPS fixes used (mode, outages), at their true times (stamp - latency), in time order;
// an unusable HDOP taken as 1.
std::vector<PlanarGpsFix> UsedFixes(const JointSmootherInput& input,
                                    const JointSmootherOptions& options) {
  std::vector<PlanarGpsFix> used;
  if (options.solve.gps_mode != GpsMode::kNone) {
    for (PlanarGpsFix fix : input.gps) {
      fix.time_s -= options.gps.latency_s;
      if (!fix.enu_m.allFinite() || InOutage(fix.time_s, options)) continue;
      if (!(fix.hdop > 0.0) || !std::isfinite(fix.hdop)) fix.hdop = 1.0;
      used.push_back(fix);
    }
  }
  std::sort(used.begin(), used.end(),
            [](const PlanarGpsFix& a, const PlanarGpsFix& b) { return a.time_s < b.time_s; });
  return used;
}

// Every keyframe_stride-th IMU sample, and the last.
std::vector<std::size_t> Keyframes(std::size_t samples, int stride) {
  std::vector<std::size_t> keyframes;
  for (std::size_t k = 0; k < samples; k += static_cast<std::size_t>(stride)) {
    keyframes.push_back(k);
  }
  if (keyframes.back() != samples - 1) keyframes.push_back(samples - 1);
  return keyframes;
}

// Preintegration per interval (Preintegration, joint_problem.h).
Preintegration Preintegrate(const JointSmootherInput& input, const std::vector<std::size_t>& keys,
                            const std::vector<double>& key_time_s, bool has_lateral, bool tilt_on) {
  const std::size_t count = keys.size(), n = input.time_s.size();
  Preintegration p;
  for (auto* v : {&p.rate_sum_rad, &p.rate_square_sum, &p.accel_sum_mps, &p.lateral_sum_mps,
                  &p.roll_rate_sum_rad, &p.pitch_rate_sum_rad, &p.interval_s, &p.rate_at_radps}) {
    v->assign(count, 0.0);
  }
  for (std::size_t i = 0; i + 1 < count; ++i) {
    for (std::size_t k = keys[i]; k < keys[i + 1]; ++k) {
      const double dt = input.time_s[k + 1] - input.time_s[k];
      p.rate_sum_rad[i] += input.gyro_z_radps[k] * dt;
      p.rate_square_sum[i] += input.gyro_z_radps[k] * input.gyro_z_radps[k] * dt;
      p.accel_sum_mps[i] += input.forward_accel_mps2[k] * dt;
      if (has_lateral) p.lateral_sum_mps[i] += input.lateral_accel_mps2[k] * dt;
      if (tilt_on) {
        p.roll_rate_sum_rad[i] += input.gyro_x_radps[k] * dt;
        p.pitch_rate_sum_rad[i] += input.gyro_y_radps[k] * dt;
      }
    }
    p.interval_s[i] = key_time_s[i + 1] - key_time_s[i];
  }
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t lo = keys[i] >= 2 ? keys[i] - 2 : 0;
    const std::size_t hi = std::min(n - 1, keys[i] + 2);
    for (std::size_t k = lo; k <= hi; ++k) p.rate_at_radps[i] += input.gyro_z_radps[k];
    p.rate_at_radps[i] /= static_cast<double>(hi - lo + 1);
  }
  return p;
}

// Magnetic yaw of IMU sample k for the initial guess: the input's calibrated yaw, or with
// mag.estimate_calibration the initial calibration applied to the raw sample.
double InitialMagYaw(const JointSmootherInput& input, const JointSmootherOptions& options,
                     std::size_t k) {
  if (!options.mag.estimate_calibration) return input.mag_yaw_enu_rad[k];
  const Eigen::Vector2d& m = input.mag_xy_tesla[k];
  return m.allFinite() ? CalibratedYawEnu(options.mag.calibration_initial, m)
                       : std::numeric_limits<double>::quiet_NaN();
}

// The problem owns neither its cost functions nor its losses (the losses are JointProblem's, one
// per factor family; the cost functions are deleted by ~JointProblem): with ownership Ceres
// counts the references of every cost function and loss in a std::map, a node of 48 bytes and
// an O(log n) insertion per residual block, which the problem neither needs nor frees before
// its end. Each cost function here serves exactly one residual block.
ceres::Problem::Options ProblemOwningNothing() {
  ceres::Problem::Options options;
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

}  // namespace

std::size_t IntervalOf(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  if (it == times.begin() || it == times.end()) return std::string::npos;
  return static_cast<std::size_t>(it - times.begin()) - 1;
}

bool InWindows(double time_s, const std::vector<TimeWindow>& windows) {
  return std::any_of(windows.begin(), windows.end(),
                     [&](const TimeWindow& w) { return time_s >= w.start_s && time_s <= w.end_s; });
}

JointProblem::JointProblem(const JointSmootherInput& input, const JointSmootherOptions& options,
                           const JointSmootherResult* start)
    : input_(input),
      options_(options),
      start_(start),
      gps_bias_on_(options.gps.bias_sigma_m != 0.0),
      has_lateral_(!input.lateral_accel_mps2.empty()),
      mag_sigma_rad_(MagFactorSigma(options.mag.error,
                                    options.mag.heading_noise_density_rad_per_sqrt_hz,
                                    options.mag.sample_interval_s)),
      keyframes_(Keyframes(input.time_s.size(), options.keyframe_stride)),
      used_(UsedFixes(input, options)),
      mag_loss_(MakeLoss(options.mag.loss)),
      gps_loss_(MakeLoss(options.gps.loss)),
      problem_(std::make_unique<ceres::Problem>(ProblemOwningNothing())) {
  for (std::size_t index : keyframes_) keyframe_time_s_.push_back(input.time_s[index]);
  estimated_.tilt =
      options.globals.estimate_tilt && !input.gyro_x_radps.empty() && !input.gyro_y_radps.empty();
  pre_ = Preintegrate(input, keyframes_, keyframe_time_s_, has_lateral_, estimated_.tilt);
  InitialGuess();
}

JointProblem::~JointProblem() {
  std::vector<ceres::ResidualBlockId> blocks;
  problem_->GetResidualBlocks(&blocks);
  for (const ceres::ResidualBlockId block : blocks) {
    delete problem_->GetCostFunctionForResidualBlock(block);
  }
}

bool JointProblem::StationaryAt(std::size_t i) const {
  return !input_.stationary.empty() && input_.stationary[keyframes_[i]];
}

// Initial guess: yaw from the magnetometer (else the gyro), speed from consecutive GPS fixes
// (else the accelerometer, clamped at zero), position from GPS where it is close in time,
// dead-reckoned elsewhere; biases and tilt 0, the globals at their options' initial values.
void JointProblem::InitialGuess() {
  const std::size_t count = keyframes_.size();
  JointBlocks& b = blocks_;
  b.heading_offset_rad = NormalizeAngle(options_.globals.heading_offset_initial_rad);
  std::vector<double> gps_times;
  for (const auto& fix : used_) gps_times.push_back(fix.time_s);
  // The yaw: a complementary filter of the gyro and the magnetic yaw (InitialYawGuess: no
  // disturbance burst's jump of more than 180 deg between keyframes, read as a 2 pi winding).
  std::vector<double> mag_at(count);
  for (std::size_t i = 0; i < count; ++i)
    mag_at[i] = InitialMagYaw(input_, options_, keyframes_[i]);
  const std::vector<double> yaw =
      InitialYawGuess(mag_at, pre_.rate_sum_rad, pre_.interval_s, b.heading_offset_rad);
  std::vector<double> speed(count, 0.0);
  b.positions.assign(count, Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < count; ++i) {
    const double t = keyframe_time_s_[i];
    const std::size_t g = IntervalOf(gps_times, t);
    const bool gps_near = g != std::string::npos && gps_times[g + 1] - gps_times[g] < 3.0;
    if (gps_near) {
      const double w = (t - gps_times[g]) / (gps_times[g + 1] - gps_times[g]);
      b.positions[i] = (1.0 - w) * used_[g].enu_m + w * used_[g + 1].enu_m;
      speed[i] = (used_[g + 1].enu_m - used_[g].enu_m).norm() / (gps_times[g + 1] - gps_times[g]);
    } else if (i > 0) {
      speed[i] = std::max(speed[i - 1] + pre_.accel_sum_mps[i - 1], 0.0);
      b.positions[i] =
          b.positions[i - 1] + pre_.interval_s[i - 1] * speed[i - 1] *
                                   Eigen::Vector2d(std::cos(yaw[i - 1]), std::sin(yaw[i - 1]));
    } else if (!used_.empty()) {
      b.positions[0] = used_.front().enu_m;
    }
    if (StationaryAt(i)) speed[i] = 0.0;
  }
  b.states.resize(count);
  for (std::size_t i = 0; i < count; ++i) b.states[i] << yaw[i], speed[i], 0.0, 0.0;
  b.tilt.assign(count, Eigen::Vector2d::Zero());
  const JointGlobalPriors& globals = options_.globals;
  b.geometry << globals.lever_arm_initial_m, globals.mount_yaw_initial_rad,
      globals.lateral_bias_initial_mps2;
  b.mount_tilt = globals.mount_tilt_initial_rad;
  b.tilt_gyro_bias = globals.tilt_gyro_bias_initial_radps;
  b.mag_tilt_gain = options_.mag.tilt_gain_initial;
  b.gyro_scale = globals.gyro_scale_initial;
  b.deviation = options_.mag.deviation_initial;
  b.disturbance.assign(options_.mag.error.On() ? count : 0, 0.0);
  if (start_ != nullptr && start_->mag_disturbance_rad.size() == b.disturbance.size()) {
    b.disturbance = start_->mag_disturbance_rad;
  }
}

// Held: what the data cannot determine (no GPS: p_0, the heading offset, the geometry; neither
// GPS nor magnetometer: the initial yaw; no tilt data: the tilt), and with hold_globals every
// global. The decisions on the tilt gain, the gyro scale and the curve are AddPriors'.
void JointProblem::HoldUnobservable() {
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  // The GPS error factors carry the time offset; held at 0 when it is not estimated.
  if (!options_.gps.estimate_delay && problem.HasParameterBlock(&b.delay_s)) {
    problem.SetParameterBlockConstant(&b.delay_s);
  }
  // Without GPS the position origin is not observable (p_0 held), nor, without the magnetometer
  // either, the initial yaw (held by x_0's manifold).
  estimated_.position0_held = gps_factors_ == 0;
  estimated_.yaw0_held = mag_factors_ == 0 && gps_factors_ == 0;
  if (estimated_.position0_held) problem.SetParameterBlockConstant(b.positions[0].data());
  if (estimated_.yaw0_held) {
    problem.SetManifold(b.states[0].data(), new ceres::SubsetManifold(kStateSize, {kStateYaw}));
  }
  for (std::size_t i = 0; i < b.tilt.size() && !estimated_.tilt; ++i) {
    problem.SetParameterBlockConstant(b.tilt[i].data());
  }
  if (mag_factors_ > 0) problem.SetManifold(&b.heading_offset_rad, AngleManifold::Create());
  // The geometry needs the lateral accelerometer and, for x_c and the lateral bias to be told
  // apart from the speed, GPS.
  estimated_.geometry =
      options_.globals.estimate_accel_geometry && has_lateral_ && gps_factors_ > 0;
  if (!estimated_.geometry) problem.SetParameterBlockConstant(b.geometry.data());
  // Without GPS the heading offset is not observable either: hold it.
  if (gps_factors_ == 0 && mag_factors_ > 0)
    problem.SetParameterBlockConstant(&b.heading_offset_rad);
  if (options_.solve.hold_globals) {
    for (double* block : {&b.heading_offset_rad, b.geometry.data(), b.mount_tilt.data(),
                          b.tilt_gyro_bias.data(), &b.delay_s, &b.mag_tilt_gain,
                          b.mag_calibration.hard_iron.data(), b.mag_calibration.shape.data()}) {
      if (problem.HasParameterBlock(block)) problem.SetParameterBlockConstant(block);
    }
  }
}

// Warm start: the free blocks at the earlier solve's values (copied into the blocks).
void JointProblem::WarmStart() {
  if (start_ == nullptr) return;
  const JointSmootherResult& s = *start_;
  if (s.keyframe_time_s != keyframe_time_s_) {
    throw Error("joint smoother: the warm start is a solve of other keyframes");
  }
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  auto set_free = [&problem](double* block, std::initializer_list<double> values) {
    if (!problem.HasParameterBlock(block) || problem.IsParameterBlockConstant(block)) return;
    std::copy(values.begin(), values.end(), block);
  };
  for (std::size_t i = 0; i < b.states.size(); ++i) {
    if (i > 0 || !estimated_.position0_held) b.positions[i] = s.position_enu_m[i];
    if (i > 0 || !estimated_.yaw0_held) b.states[i](kStateYaw) = s.yaw_enu_rad[i];
    b.states[i].tail<kStateSize - 1>() << s.speed_mps[i], s.gyro_bias_radps[i],
        s.accel_bias_mps2[i];
    if (i < s.pitch_rad.size()) set_free(b.tilt[i].data(), {s.pitch_rad[i], s.roll_rad[i]});
  }
  using G = JointGlobal;
  set_free(&b.heading_offset_rad, {s.Global(G::kHeadingOffset)});
  set_free(b.geometry.data(),
           {s.Global(G::kLeverArm), s.Global(G::kMountYaw), s.Global(G::kLateralAccelBias)});
  set_free(b.mount_tilt.data(), {s.Global(G::kMountPitch), s.Global(G::kMountRoll)});
  set_free(b.tilt_gyro_bias.data(), {s.Global(G::kGyroXBias), s.Global(G::kGyroYBias)});
  set_free(&b.delay_s, {s.Global(G::kGpsLatency) - options_.gps.latency_s});
  set_free(&b.mag_tilt_gain, {s.Global(G::kMagTiltGain)});
  set_free(&b.gyro_scale, {s.Global(G::kGyroZScale)});
  const Eigen::Vector4d c = s.MagDeviation();
  set_free(b.deviation.data(), {c[0], c[1], c[2], c[3]});
  if (options_.mag.estimate_calibration && s.mag_calibration.field_tesla > 0.0) {
    const Eigen::Vector2d hard =
        s.mag_calibration.hard_iron_tesla / options_.mag.calibration_initial.field_tesla;
    const Eigen::Vector2d shape = SoftIronShape2d(s.mag_calibration.soft_iron);
    set_free(b.mag_calibration.hard_iron.data(), {hard.x(), hard.y()});
    set_free(b.mag_calibration.shape.data(), {shape.x(), shape.y()});
  }
}

// The reduced problem of free_windows: every parameter block held except the keyframes inside
// the windows (position, state, tilt) and the GPS error states. Blocks already constant stay so.
void JointProblem::HoldOutsideFreeWindows() {
  const std::vector<TimeWindow>& windows = options_.solve.free_windows;
  if (windows.empty()) return;
  if (start_ == nullptr) throw Error("joint smoother: free windows need a warm start");
  std::vector<double*> free;
  for (std::size_t i = 0; i < keyframe_time_s_.size(); ++i) {
    if (!InWindows(keyframe_time_s_[i], windows)) continue;
    free.insert(free.end(),
                {blocks_.positions[i].data(), blocks_.states[i].data(), blocks_.tilt[i].data()});
  }
  for (Eigen::Vector2d& bias : blocks_.gps_bias) free.push_back(bias.data());
  std::vector<double*> all;
  problem_->GetParameterBlocks(&all);
  std::sort(free.begin(), free.end());
  for (double* block : all) {
    if (!std::binary_search(free.begin(), free.end(), block)) {
      problem_->SetParameterBlockConstant(block);
    }
  }
}

void JointProblem::Solve(ceres::Solver::Summary* summary) {
  if (!options_.solve.run) return;
  ceres::Solve(MakeSolverOptions(options_.solve.settings), problem_.get(), summary);
  if (!summary->IsSolutionUsable()) throw Error("joint smoother failed: " + summary->message);
}

}  // namespace nav::solvers::joint
