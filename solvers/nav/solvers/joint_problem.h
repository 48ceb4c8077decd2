// The joint smoother's Ceres problem in parts (joint_smoother.h has the model,
// docs/solvers/joint-smoother.md every formula): the keyframes and their preintegrated IMU sums,
// the initial guess, the parameter blocks, one adder per factor family, the held parameters, the
// solve and the extraction of the result. SmoothDrive (joint_smoother.cc) runs them in order;
// the order of the adders is the order of the residual blocks, which the solution's bits depend
// on. Internal to the joint smoother.
//
// Files: joint_problem.cc (keyframes, preintegration, initial guess, held parameters, warm
// start, solve), joint_factor_adders.cc (the factors), joint_extraction.cc (the result, the
// globals, the covariances and the evidence).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ceres/problem.h>
#include <Eigen/Core>

#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/joint_state_factors.h"
#include "nav/solvers/observability.h"

namespace nav::solvers::joint {

// Index i of the interval [times_i, times_{i+1}) holding t, or npos outside.
std::size_t IntervalOf(const std::vector<double>& times, double t);
bool InWindows(double time_s, const std::vector<TimeWindow>& windows);

// The IMU samples summed over each keyframe interval [t_i, t_{i+1}) (entry i; the last entry 0):
// G_i = sum w_z dt [rad], W2_i = sum w_z^2 dt [rad^2/s], S_i = sum a_x dt [m/s], the lateral
// accelerometer's S_y [m/s] and the gyro x/y sums [rad] (when present), T_i [s]; and the yaw rate
// about each keyframe (the mean of +-2 samples) [rad/s] for dW_i = omega(t_{i+1}) - omega(t_i).
struct Preintegration {
  std::vector<double> rate_sum_rad, rate_square_sum, accel_sum_mps, lateral_sum_mps;
  std::vector<double> roll_rate_sum_rad, pitch_rate_sum_rad, interval_s, rate_at_radps;
};

// The calibration globals: hard iron c / F0 and the soft-iron shape (a, l21), and the ids of
// their heading factors (for the observability analysis).
struct MagCalibrationBlocks {
  Eigen::Vector2d hard_iron = Eigen::Vector2d::Zero();
  Eigen::Vector2d shape = Eigen::Vector2d::Zero();
  std::vector<ceres::ResidualBlockId> factors;
};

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
// A residual block's rows: all of one family (a Family), or IntervalOnStates' (motion E, N,
// gyro, gyro and accelerometer bias walks) or AccelerometersOnStates' (forward, lateral).
constexpr std::uint8_t kIntervalRows = kFamilies;
constexpr std::uint8_t kAccelRows = kFamilies + 1;

// The factors' residual blocks and their rows' layout; FamilyRms evaluates them at the solution
// (every factor is already whitened: r = (measured - predicted) / sigma), robust losses not
// applied.
class FactorFamilies {
 public:
  void Add(ceres::ResidualBlockId id, std::uint8_t rows) {
    blocks_.push_back(id);
    rows_.push_back(rows);
  }
  std::vector<JointFactorFamily> FamilyRms(const ceres::Problem& problem) const;

 private:
  std::vector<ceres::ResidualBlockId> blocks_;
  std::vector<std::uint8_t> rows_;
};

// The parameter blocks (Ceres holds pointers into them: sized once, never resized).
struct JointBlocks {
  std::vector<Eigen::Vector2d> positions;  // p_i = [E, N] [m]
  std::vector<JointState> states;          // x_i = [yaw, v, b_g, b_a]
  std::vector<Eigen::Vector2d> tilt;       // (theta_i, phi_i) [rad]
  double heading_offset_rad = 0.0;
  Eigen::Vector3d geometry = Eigen::Vector3d::Zero();        // x_c [m], mu [rad], b_y [m/s^2]
  Eigen::Vector2d mount_tilt = Eigen::Vector2d::Zero();      // pitch, roll [rad]
  Eigen::Vector2d tilt_gyro_bias = Eigen::Vector2d::Zero();  // gyro x, y [rad/s]
  double delay_s = 0.0;                                 // GPS time offset d beyond gps.latency_s
  double mag_tilt_gain = 0.0;                           // tan(inclination)
  double gyro_scale = 0.0;                              // gyro z scale factor s
  Eigen::Vector4d deviation = Eigen::Vector4d::Zero();  // (B, C, D2, E) [rad]
  std::vector<double> disturbance;                      // d_i [rad], with mag.error on
  MagCalibrationBlocks mag_calibration;                 // with mag.estimate_calibration
  std::vector<Eigen::Vector2d> gps_bias;                // b_j [m], with gps.bias_sigma_m > 0
};

// Which globals the problem estimates (decided by AddPriors and HoldUnobservable, read by the
// extraction).
struct JointEstimated {
  bool tilt = false;  // tilt states, mounting tilt and gyro x/y bias
  bool geometry = false;
  bool gain = false;
  bool gyro_scale = false;
  bool deviation = false;
  bool position0_held = false;
  bool yaw0_held = false;
};

// A global of JointSmootherResult::globals: its block, the index in it and whether it was
// estimated.
struct GlobalSlot {
  double* block;
  int index;
  bool estimated;
};

class JointProblem {
 public:
  // Checks nothing (CheckInput before); builds the keyframes, the preintegration, the GPS fixes
  // used and the initial guess into the blocks.
  JointProblem(const JointSmootherInput& input, const JointSmootherOptions& options,
               const JointSmootherResult* start);
  JointProblem(const JointProblem&) = delete;
  JointProblem& operator=(const JointProblem&) = delete;
  ~JointProblem();

  // The factors, in this order (joint_factor_adders.cc).
  void AddKeyframeFactors();        // per keyframe: mag disturbance, heading, zero speed, road
                                    // tilt, then its interval's IMU factors
  void AddMagCalibrationFactors();  // with mag.estimate_calibration
  void AddGpsFactors();             // the GPS error states and the fixes
  void AddPriors();  // first biases, geometry, tilt gyro bias, tilt gain, d, gyro scale, curve
  // The blocks the data do not determine held (joint_problem.cc), and hold_globals.
  void HoldUnobservable();
  // The warm start's values in the free blocks, the free windows, and the solve.
  void WarmStart();
  void HoldOutsideFreeWindows();
  void Solve(ceres::Solver::Summary* summary);
  // The result (joint_extraction.cc): states, globals, covariances, evidence, magnetometer
  // statistics.
  JointSmootherResult Extract(ceres::Solver::Summary summary);

 private:
  void InitialGuess();
  void AddIntervalFactors(std::size_t i);
  std::vector<JointGlobalEstimate> GlobalsAtSolution();
  void ComputeGlobalAndPositionCovariances(JointSmootherResult* result);
  void FinishMagCalibration(JointSmootherResult* result) const;
  ObservabilityReport MagCalibrationObservability();
  void MagneticHeadingStatistics(JointSmootherResult* result) const;
  bool StationaryAt(std::size_t i) const;

  const JointSmootherInput& input_;
  const JointSmootherOptions& options_;
  const JointSmootherResult* start_;
  bool gps_bias_on_ = false;
  bool has_lateral_ = false;
  double mag_sigma_rad_ = 0.0;
  std::vector<std::size_t> keyframes_;  // IMU sample index of each keyframe
  std::vector<double> keyframe_time_s_;
  std::vector<PlanarGpsFix> used_;  // GPS fixes used (mode, outages), at their true times
  Preintegration pre_;
  JointBlocks blocks_;
  JointEstimated estimated_;
  std::size_t gps_factors_ = 0;
  std::size_t mag_factors_ = 0;
  std::vector<double> gps_bias_stamp_s_;
  // Sum of ln sigma over the rows whose sigma an evidence search changes (GPS, GPS error states,
  // gyro bias walk): the log evidence's normaliser.
  double evidence_log_sigma_sum_ = 0.0;
  std::unique_ptr<ceres::LossFunction> mag_loss_;
  std::unique_ptr<ceres::LossFunction> gps_loss_;
  std::unique_ptr<ceres::Problem> problem_;
  FactorFamilies families_;        // the factors' blocks (not the priors) for factor_families
  std::vector<GlobalSlot> slots_;  // GlobalsAtSolution's, in the result's order
};

}  // namespace nav::solvers::joint
