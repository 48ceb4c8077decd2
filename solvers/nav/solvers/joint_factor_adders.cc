// The joint problem's factors, one adder per family (joint_problem.h); the functors and their
// residuals, units and weights are in joint_smoother_factors.h, joint_state_factors.h,
// mag_error_factors.h and priors.h, the model in docs/solvers/joint-smoother.md.
#include <cmath>
#include <limits>
#include <string>

#include "nav/solvers/joint_problem.h"
#include "nav/solvers/joint_smoother_factors.h"
#include "nav/solvers/mag_error_factors.h"
#include "nav/solvers/priors.h"

namespace nav::solvers::joint {
namespace {

// The GPS error states of gps.bias_sigma_m > 0 (JointGpsModel): one 2D bias b_j per fix of
// `used` (fixes less than 1 ms apart share one), zero or `start`'s value at first, the prior
// b_0 ~ N(0, sigma_b^2) and the Gauss-Markov factor between consecutive states. `bias` is sized
// here and must not be resized while `problem` uses it; `stamps` gets the states' stamps (input
// clock: fix time + latency), and `log_sigma_sum` the factors' sum of ln sigma over their rows.
// Returns the state of each fix.
std::vector<std::size_t> AddGpsBiasStates(
    ceres::Problem& problem, const std::vector<PlanarGpsFix>& used, const JointGpsModel& gps,
    const JointSmootherResult* start, std::vector<double>* stamps,
    std::vector<Eigen::Vector2d>* bias, double* log_sigma_sum) {
  constexpr double kSameFixS = 1e-3;
  std::vector<std::size_t> state_of;
  for (const PlanarGpsFix& fix : used) {
    const double stamp = fix.time_s + gps.latency_s;
    if (stamps->empty() || stamp - stamps->back() > kSameFixS) stamps->push_back(stamp);
    state_of.push_back(stamps->size() - 1);
  }
  bias->assign(stamps->size(), Eigen::Vector2d::Zero());
  for (std::size_t j = 0; j < stamps->size(); ++j) {
    if (start != nullptr) (*bias)[j] = start->GpsBiasAt((*stamps)[j]);
    const double sigma = j == 0 ? gps.bias_sigma_m
                                : GpsBiasProcessResidual::Sigma((*stamps)[j] - (*stamps)[j - 1],
                                                                gps.bias_sigma_m, gps.bias_tau_s);
    if (j == 0) {
      problem.AddResidualBlock(GaussianPriorResidual<2>::Create(Eigen::Vector2d::Zero(),
                                                                Eigen::Vector2d::Constant(sigma)),
                               nullptr, (*bias)[0].data());
    } else {
      problem.AddResidualBlock(GpsBiasProcessResidual::Create((*stamps)[j] - (*stamps)[j - 1],
                                                              gps.bias_sigma_m, gps.bias_tau_s),
                               nullptr, (*bias)[j - 1].data(), (*bias)[j].data());
    }
    // Each 2-row factor's ln sigma (the evidence's normaliser): the prior's, then the process'.
    *log_sigma_sum += 2.0 * std::log(sigma);
  }
  return state_of;
}

}  // namespace

// Per keyframe i its own factors (magnetometer disturbance process, magnetic heading, zero
// speed, road tilt), then those of the interval [t_i, t_{i+1}]: residual blocks in time order,
// so that each pass of Ceres over the Jacobian and J^T J (evaluation, products, factorisation)
// sweeps the keyframes once, in memory order (docs/benchmarks-history.md, "2026-12-15
// 06:00-09:10 UTC: joint smoother growth").
void JointProblem::AddKeyframeFactors() {
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const double mag = options_.mag.estimate_calibration ? std::numeric_limits<double>::quiet_NaN()
                                                         : input_.mag_yaw_enu_rad[keyframes_[i]];
    if (!b.disturbance.empty()) {
      AddMagDisturbanceFactor(problem, keyframe_time_s_, options_.mag.error, i, &b.disturbance);
    }
    if (std::isfinite(mag)) {
      families_.Add(
          b.disturbance.empty()
              ? problem.AddResidualBlock(MagTiltedOnState::Create({mag, mag_sigma_rad_}),
                                         mag_loss_.get(), b.states[i].data(), &b.heading_offset_rad,
                                         b.tilt[i].data(), b.mount_tilt.data(), &b.mag_tilt_gain)
              : problem.AddResidualBlock(MagTiltedDisturbedOnState::Create({mag, mag_sigma_rad_}),
                                         mag_loss_.get(), b.states[i].data(), &b.heading_offset_rad,
                                         b.tilt[i].data(), b.mount_tilt.data(), &b.mag_tilt_gain,
                                         &b.disturbance[i], b.deviation.data()),
          kMagHeading);
      ++mag_factors_;
    }
    if (StationaryAt(i)) {
      families_.Add(
          problem.AddResidualBlock(ZeroSpeedOnState::Create({options_.imu.zero_speed_sigma_mps}),
                                   nullptr, b.states[i].data()),
          kZeroSpeed);
    }
    if (estimated_.tilt) {
      families_.Add(
          problem.AddResidualBlock(RoadTiltResidual::Create(options_.globals.road_tilt_sigma_rad),
                                   nullptr, b.tilt[i].data(), b.mount_tilt.data()),
          kRoadTilt);
    }
    if (i + 1 < keyframes_.size()) AddIntervalFactors(i);
  }
}

// Interval i's IMU factors: motion, gyro and bias walks (IntervalOnStates), the accelerometers
// (forward, with the lateral one when present) and the tilt kinematics; sigma = q sqrt(T).
void JointProblem::AddIntervalFactors(std::size_t i) {
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  const JointImuNoise& q = options_.imu;
  const double t = pre_.interval_s[i], g = q.gravity_mps2;
  const double gyro_bias_walk_sigma =
      RandomWalkSigma(q.gyro_bias_walk_radps2_per_sqrt_hz, t, "gyro bias walk");
  evidence_log_sigma_sum_ += std::log(gyro_bias_walk_sigma);
  const ceres::ResidualBlockId motion = problem.AddResidualBlock(
      IntervalOnStates::Create(
          {{t, RandomWalkSigma(q.motion_noise_density_m_per_sqrt_s, t, "motion noise")},
           {pre_.rate_sum_rad[i], t,
            RandomWalkSigma(q.gyro_noise_density_radps_per_sqrt_hz, t, "gyro noise")},
           {gyro_bias_walk_sigma},
           {RandomWalkSigma(q.accel_bias_walk_mps3_per_sqrt_hz, t, "accel bias walk")}}),
      nullptr, b.positions[i].data(), b.positions[i + 1].data(), b.states[i].data(),
      b.states[i + 1].data(), &b.gyro_scale);
  families_.Add(motion, kIntervalRows);
  const ForwardAccelResidual forward{
      pre_.accel_sum_mps[i],
      pre_.rate_sum_rad[i],
      pre_.rate_square_sum[i],
      t,
      g,
      RandomWalkSigma(q.accel_noise_density_mps2_per_sqrt_hz, t, "accel noise")};
  const ceres::ResidualBlockId accel = problem.AddResidualBlock(
      has_lateral_ ? AccelerometersOnStates::Create(
                         forward, {pre_.lateral_sum_mps[i], pre_.rate_sum_rad[i],
                                   pre_.rate_at_radps[i + 1] - pre_.rate_at_radps[i], t, g,
                                   RandomWalkSigma(q.lateral_accel_noise_density_mps2_per_sqrt_hz,
                                                   t, "lateral accel noise")})
                   : ForwardAccelOnStates::Create(forward),
      nullptr, b.states[i].data(), b.states[i + 1].data(), b.tilt[i].data(), b.tilt[i + 1].data(),
      b.geometry.data());
  families_.Add(accel, has_lateral_ ? kAccelRows : std::uint8_t{kForwardAccel});
  if (estimated_.tilt) {
    families_.Add(
        problem.AddResidualBlock(
            TiltProcessResidual::Create(
                pre_.roll_rate_sum_rad[i], pre_.pitch_rate_sum_rad[i], pre_.rate_sum_rad[i], t,
                RandomWalkSigma(q.tilt_gyro_noise_density_radps_per_sqrt_hz, t, "tilt gyro noise")),
            nullptr, b.tilt[i].data(), b.tilt[i + 1].data(), b.tilt_gyro_bias.data()),
        kTilt);
  }
}

// Drive-only magnetometer calibration: the heading factors through the calibration globals,
// with weak priors about the initial guess.
void JointProblem::AddMagCalibrationFactors() {
  if (!options_.mag.estimate_calibration) return;
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  MagCalibrationBlocks& calibration = b.mag_calibration;
  const MagCalibration2d& initial = options_.mag.calibration_initial;
  calibration.hard_iron = initial.hard_iron_tesla / initial.field_tesla;
  calibration.shape = SoftIronShape2d(initial.soft_iron);
  for (std::size_t i = 0; i < keyframes_.size(); ++i) {
    const Eigen::Vector2d& m = input_.mag_xy_tesla[keyframes_[i]];
    if (!m.allFinite()) continue;
    const MagHeadingResidualCalibrated heading{m / initial.field_tesla, mag_sigma_rad_};
    calibration.factors.push_back(
        b.disturbance.empty()
            ? problem.AddResidualBlock(MagCalibratedOnState::Create(heading), mag_loss_.get(),
                                       b.states[i].data(), &b.heading_offset_rad, b.tilt[i].data(),
                                       b.mount_tilt.data(), &b.mag_tilt_gain,
                                       calibration.hard_iron.data(), calibration.shape.data())
            : problem.AddResidualBlock(
                  MagCalibratedDisturbedOnState::Create(heading, CalibratedYawEnu(initial, m)),
                  mag_loss_.get(), b.states[i].data(), &b.heading_offset_rad, b.tilt[i].data(),
                  b.mount_tilt.data(), &b.mag_tilt_gain, calibration.hard_iron.data(),
                  calibration.shape.data(), &b.disturbance[i], b.deviation.data()));
    families_.Add(calibration.factors.back(), kMagHeading);
    ++mag_factors_;
  }
  if (calibration.factors.empty()) return;
  problem.AddResidualBlock(
      GaussianPriorResidual<2>::Create(
          calibration.hard_iron,
          Eigen::Vector2d::Constant(options_.mag.hard_iron_prior_sigma_fraction)),
      nullptr, calibration.hard_iron.data());
  problem.AddResidualBlock(
      GaussianPriorResidual<2>::Create(
          calibration.shape, Eigen::Vector2d::Constant(options_.mag.soft_iron_prior_sigma)),
      nullptr, calibration.shape.data());
}

// The GPS error states (with gps.bias_sigma_m > 0), then one GpsPositionResidual per fix inside
// the keyframes, interpolated at the fix's true time, with the time-offset term (estimate_delay
// or error states: the latter carry d, held when not estimated) and the error-state term.
void JointProblem::AddGpsFactors() {
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  const std::vector<std::size_t> bias_of =
      gps_bias_on_ ? AddGpsBiasStates(problem, used_, options_.gps, start_, &gps_bias_stamp_s_,
                                      &b.gps_bias, &evidence_log_sigma_sum_)
                   : std::vector<std::size_t>();
  const GpsPositionResidual::Terms terms{options_.gps.estimate_delay || gps_bias_on_, gps_bias_on_};
  for (std::size_t f = 0; f < used_.size(); ++f) {
    const PlanarGpsFix& fix = used_[f];
    const std::size_t i = IntervalOf(keyframe_time_s_, fix.time_s);
    if (i == std::string::npos) continue;
    const double w = (fix.time_s - keyframe_time_s_[i]) / pre_.interval_s[i];
    const double sigma = options_.gps.sigma_m * fix.hdop;
    evidence_log_sigma_sum_ += 2.0 * std::log(sigma);
    std::vector<double*> blocks = {b.positions[i].data(), b.positions[i + 1].data()};
    if (terms.time_offset) blocks.push_back(&b.delay_s);
    if (terms.error_state) blocks.push_back(b.gps_bias[bias_of[f]].data());
    problem.AddResidualBlock(
        GpsPositionResidual::Create(terms, w, pre_.interval_s[i], fix.enu_m, sigma),
        gps_loss_.get(), blocks);
    ++gps_factors_;
  }
}

// The priors, and which of the tilt gain, the gyro scale and the deviation curve are estimated:
// the first keyframe's biases, the geometry (x_c about its initial value, mu and b_y about 0),
// the gyro x/y bias, the tilt gain (held unless estimated: it needs the tilt and GPS), the time
// offset d, the gyro scale (needs GPS), the deviation curve (needs GPS).
void JointProblem::AddPriors() {
  ceres::Problem& problem = *problem_;
  JointBlocks& b = blocks_;
  const JointGlobalPriors& globals = options_.globals;
  const JointImuNoise& imu = options_.imu;
  using Scalar = Eigen::Matrix<double, 1, 1>;
  auto prior1 = [&](double* x, double mean, double sigma) {
    problem.AddResidualBlock(GaussianPriorResidual<1>::Create(Scalar(mean), Scalar(sigma)), nullptr,
                             x);
  };
  problem.AddResidualBlock(
      BiasPriorsOnState::Create(
          {{Scalar(imu.gyro_bias_prior_mean_radps), Scalar(imu.gyro_bias_prior_sigma_radps)},
           {Scalar(imu.accel_bias_prior_mean_mps2), Scalar(imu.accel_bias_prior_sigma_mps2)}}),
      nullptr, b.states[0].data());
  problem.AddResidualBlock(
      GaussianPriorResidual<3>::Create(
          Eigen::Vector3d(globals.lever_arm_initial_m, 0.0, 0.0),
          Eigen::Vector3d(globals.lever_arm_prior_sigma_m, globals.mount_yaw_prior_sigma_rad,
                          globals.lateral_bias_prior_sigma_mps2)),
      nullptr, b.geometry.data());
  if (estimated_.tilt) {
    problem.AddResidualBlock(
        GaussianPriorResidual<2>::Create(
            Eigen::Vector2d::Zero(),
            Eigen::Vector2d::Constant(globals.tilt_gyro_bias_prior_sigma_radps)),
        nullptr, b.tilt_gyro_bias.data());
  }
  const bool gps = gps_factors_ > 0, held = options_.solve.hold_globals;
  // The tilt gain needs the tilt and a heading reference other than the magnetometer (GPS).
  estimated_.gain = options_.mag.estimate_tilt_gain && estimated_.tilt && mag_factors_ > 0 && gps;
  if (mag_factors_ > 0) {
    prior1(&b.mag_tilt_gain, options_.mag.tilt_gain_initial, options_.mag.tilt_gain_prior_sigma);
    if (!estimated_.gain) problem.SetParameterBlockConstant(&b.mag_tilt_gain);
    // Without tilt states the mounting tilt would only act as a magnetometer correction.
    if (!estimated_.tilt) problem.SetParameterBlockConstant(b.mount_tilt.data());
  }
  if (options_.gps.estimate_delay && gps) prior1(&b.delay_s, 0.0, options_.gps.delay_prior_sigma_s);
  // The gyro scale needs a heading reference the magnetometer's slow errors do not share (GPS).
  estimated_.gyro_scale =
      globals.estimate_gyro_scale && gps && !held && problem.HasParameterBlock(&b.gyro_scale);
  if (estimated_.gyro_scale) {
    prior1(&b.gyro_scale, globals.gyro_scale_initial, globals.gyro_scale_prior_sigma);
  } else if (problem.HasParameterBlock(&b.gyro_scale)) {
    problem.SetParameterBlockConstant(&b.gyro_scale);
  }
  // The deviation curve, like the heading offset, needs GPS.
  const bool has_curve = problem.HasParameterBlock(b.deviation.data());
  estimated_.deviation = has_curve && options_.mag.estimate_deviation && gps && !held;
  if (estimated_.deviation) {
    problem.AddResidualBlock(GaussianPriorResidual<4>::Create(
                                 options_.mag.deviation_initial,
                                 Eigen::Vector4d::Constant(options_.mag.deviation_prior_sigma_rad)),
                             nullptr, b.deviation.data());
  } else if (has_curve) {
    problem.SetParameterBlockConstant(b.deviation.data());
  }
}

}  // namespace nav::solvers::joint
