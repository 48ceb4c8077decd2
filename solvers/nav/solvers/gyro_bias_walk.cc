#include "nav/solvers/gyro_bias_walk.h"

#include <algorithm>

#include "nav/core/strings.h"

namespace nav::solvers {
GyroBiasWalkEstimate LearnGyroBiasWalk(const GyroBiasWalkSettings& settings,
                                       const JointSmootherInput& input,
                                       JointSmootherOptions* options, JointSmootherResult* joint) {
  GyroBiasWalkEstimate e;
  double& density = options->imu.gyro_bias_walk_radps2_per_sqrt_hz;
  e.start_radps2_per_sqrt_hz = density;
  e.chosen_radps2_per_sqrt_hz = density;
  if (!settings.learn) {
    e.reason = "not asked";
    return e;
  }
  if (joint->gps_factors < static_cast<std::size_t>(settings.min_gps_factors)) {
    e.reason = std::to_string(joint->gps_factors) + " GPS factors (fewer than " +
               std::to_string(settings.min_gps_factors) + ")";
    return e;
  }
  // The model about the solution: no solve, no covariances, the evidence only.
  JointSmootherOptions at = *options;
  at.solve.run = false;
  at.solve.compute_log_evidence = true;
  at.covariance.compute = false;
  const auto log_evidence = [&](double q) {
    at.imu.gyro_bias_walk_radps2_per_sqrt_hz = q;
    return SmoothDrive(input, at, *joint).log_evidence;
  };
  const EvidenceGrid grid{
      std::clamp(density, settings.min_radps2_per_sqrt_hz, settings.max_radps2_per_sqrt_hz),
      settings.step, settings.min_radps2_per_sqrt_hz, settings.max_radps2_per_sqrt_hz,
      settings.evidence_min_gain_nats};
  MaximiseLogEvidence(grid, log_evidence, &e.evidence);
  const double chosen = LoosestWithin(e.evidence, settings.evidence_tolerance_nats);
  e.learned = true;
  e.tolerance_nats = settings.evidence_tolerance_nats;
  e.chosen_radps2_per_sqrt_hz = chosen;
  density = chosen;
  *joint = SmoothDrive(input, *options, *joint);
  return e;
}

std::string GyroBiasWalkEstimate::Describe() const {
  std::string line =
      "gyro bias walk " + Significant(chosen_radps2_per_sqrt_hz, 2) + " rad/s^2/sqrt(Hz)";
  if (!learned) return line + " (given; not learned: " + reason + ")";
  line += " (the loosest within " + Fixed(tolerance_nats, 1) + " nat of the best evidence, from " +
          Significant(start_radps2_per_sqrt_hz, 2) + ")";
  std::vector<EvidencePoint> tried = evidence;
  std::sort(tried.begin(), tried.end(), [](const EvidencePoint& a, const EvidencePoint& b) {
    return a.parameter < b.parameter;
  });
  double best = -std::numeric_limits<double>::infinity();
  for (const EvidencePoint& point : tried) best = std::max(best, point.log_evidence);
  std::vector<std::string> items;
  for (const EvidencePoint& point : tried) {
    items.push_back(Significant(point.parameter, 2) + " " + Fixed(point.log_evidence - best, 1));
  }
  return line + "; log evidence by density: " + Join(items);
}

}  // namespace nav::solvers
