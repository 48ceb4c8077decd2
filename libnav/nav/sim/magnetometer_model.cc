#include "nav/sim/magnetometer_model.h"

#include <cmath>

#include "nav/core/error.h"
#include "nav/core/units.h"
#include "nav/sim/random_streams.h"

namespace nav::sim {

Eigen::Vector3d EarthFieldEnu(const MagnetometerConfig& config) {
  const double horizontal = config.field_tesla * std::cos(config.inclination_rad);
  return Eigen::Vector3d(horizontal * std::sin(config.declination_rad),
                         horizontal * std::cos(config.declination_rad),
                         -config.field_tesla * std::sin(config.inclination_rad));
}

MagnetometerModel::MagnetometerModel(const MagnetometerConfig& config, bool noise,
                                     std::uint64_t seed, const Eigen::Matrix3d& mount,
                                     double rate_hz, double duration_s)
    : config_(config),
      noise_(noise),
      mount_(mount),
      field_enu_(EarthFieldEnu(config)),
      sigma_(config.noise_density_tesla * std::sqrt(rate_hz)),
      rng_(MakeStream(seed, Stream::kMagNoise)) {
  if ((config.soft_iron - config.soft_iron.transpose()).cwiseAbs().maxCoeff() > 1e-12) {
    throw Error("simulator: the soft-iron matrix must be symmetric");
  }
  if (noise_ && config.disturbance_rate_per_min > 0.0 && config.disturbance_duration_s > 0.0) {
    std::mt19937_64 events = MakeStream(seed, Stream::kMagDisturbance);
    std::exponential_distribution<double> gap(config.disturbance_rate_per_min / 60.0);
    for (double t = gap(events); t < duration_s; t += gap(events)) {
      Eigen::Vector3d direction(normal_(events), normal_(events), normal_(events));
      bursts_.push_back({t, direction.normalized()});
    }
  }
}

Eigen::Vector3d MagnetometerModel::Sample(const MotionState& state) {
  const Eigen::Vector3d m_case =
      mount_.transpose() * (state.vehicle_to_enu.transpose() * field_enu_);
  Eigen::Vector3d m = config_.soft_iron * m_case + config_.hard_iron_tesla;
  last_disturbance_.setZero();
  if (!noise_) return m;
  const double length = config_.disturbance_duration_s;
  while (first_burst_ < bursts_.size() && bursts_[first_burst_].start_s + length < state.t_s) {
    ++first_burst_;
  }
  for (std::size_t i = first_burst_; i < bursts_.size() && bursts_[i].start_s <= state.t_s; ++i) {
    const double x = (state.t_s - bursts_[i].start_s) / length;
    if (x > 1.0) continue;
    last_disturbance_ +=
        config_.disturbance_tesla * 0.5 * (1.0 - std::cos(2.0 * kPi * x)) * bursts_[i].direction;
  }
  m += last_disturbance_;
  for (int i = 0; i < 3; ++i) m[i] += sigma_ * normal_(rng_);
  return m;
}

}  // namespace nav::sim
