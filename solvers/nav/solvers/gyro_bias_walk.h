// The gyro z bias random-walk density learned from a GPS-aided joint solve by its evidence
// (docs/solvers/gyro-bias-walk.md). Where GPS holds the heading, the bias states are determined
// by the gyro against that heading, and the density q_bg of their walk
// (BiasWalkResidual, sigma q_bg sqrt(T) per keyframe interval) is the one constant that decides
// how far the bias may follow the magnetometer where GPS is absent: too loose and the bias
// follows the magnetometer's disturbances (a heading error of seconds to minutes), too tight and
// it cannot follow the gyro's own instability.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "nav/solvers/evidence_search.h"
#include "nav/solvers/joint_smoother.h"

namespace nav::solvers {

struct GyroBiasWalkSettings {
  bool learn = true;
  // The search: from the options' density, factors of `step` within [min, max]
  // [rad/s^2/sqrt(Hz)]. The bounds span the MEMS range: 1e-7 (a tactical-grade gyro's in-run
  // stability) to 1e-3 (a bias that moves by a degree per second within a minute).
  double step = 3.0;
  double min_radps2_per_sqrt_hz = 1e-7;
  double max_radps2_per_sqrt_hz = 1e-3;
  // Fewest GPS factors in the solve: below, the heading is the magnetometer's and the gyro's
  // alone, and their evidence cannot tell a bias walk from a magnetic disturbance.
  int min_gps_factors = 60;
  // The density chosen: the loosest whose log evidence is within this of the best
  // (LoosestWithin). Where the drive cannot tell a steady bias from a slowly wandering one, the
  // wandering one is kept, so the covariance of the GPS-free heading stays honest.
  double evidence_tolerance_nats = 0.5;
  // The search stops where a step gains less than this [nats]: on the flat part of the evidence
  // further densities cannot move the choice by more than a fraction of a step.
  double evidence_min_gain_nats = 0.05;
};

// What the search did, for the user (stdout, summary.txt).
struct GyroBiasWalkEstimate {
  bool learned = false;
  std::string reason;  // why not learned (empty when learned)
  double start_radps2_per_sqrt_hz = std::numeric_limits<double>::quiet_NaN();
  double chosen_radps2_per_sqrt_hz = std::numeric_limits<double>::quiet_NaN();
  double tolerance_nats = std::numeric_limits<double>::quiet_NaN();
  std::vector<EvidencePoint> evidence;  // the densities tried, in the order evaluated
  std::string Describe() const;         // one line
};

// With settings.learn and at least min_gps_factors GPS factors in `joint` (solved with
// `options`): the log evidence L(q_bg) (JointSmootherResult::log_evidence) of the Gauss-Newton
// model about `joint` (the problem built there, not solved: one Jacobian and one factorisation
// per density), searched along the grid (MaximiseLogEvidence); options->imu's density is set to
// the loosest within settings.evidence_tolerance_nats of the best (LoosestWithin) and `joint`
// re-solved there, warm-started from itself. Otherwise nothing changes.
GyroBiasWalkEstimate LearnGyroBiasWalk(const GyroBiasWalkSettings& settings,
                                       const JointSmootherInput& input,
                                       JointSmootherOptions* options, JointSmootherResult* joint);

}  // namespace nav::solvers
