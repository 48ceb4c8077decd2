#include "nav/sim/magnetometer_model.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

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
  const bool anomalies = noise_ && config.anomaly_rate_per_min > 0.0;
  if (anomalies &&
      !(config.anomaly_min_duration_s > 0.0 &&
        config.anomaly_max_duration_s >= config.anomaly_min_duration_s &&
        config.anomaly_min_rad >= 0.0 && config.anomaly_max_rad >= config.anomaly_min_rad)) {
    throw Error(
        "simulator: magnetic anomalies need 0 < min duration <= max duration and 0 <= min angle "
        "<= max angle");
  }
  if (anomalies) {
    std::mt19937_64 events = MakeStream(seed, Stream::kMagAnomaly);
    std::exponential_distribution<double> gap(config.anomaly_rate_per_min / 60.0);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (double t = gap(events); t < duration_s; t += gap(events)) {
      const double length =
          config.anomaly_min_duration_s +
          (config.anomaly_max_duration_s - config.anomaly_min_duration_s) * unit(events);
      const double peak =
          config.anomaly_min_rad + (config.anomaly_max_rad - config.anomaly_min_rad) * unit(events);
      anomalies_.push_back({t, length, unit(events) < 0.5 ? -peak : peak});
    }
    max_anomaly_duration_s_ = config.anomaly_max_duration_s;
  }
}

double MagnetometerModel::AnomalyAt(double t_s) {
  while (first_anomaly_ < anomalies_.size() &&
         anomalies_[first_anomaly_].start_s + max_anomaly_duration_s_ < t_s) {
    ++first_anomaly_;
  }
  double e = 0.0;
  for (std::size_t i = first_anomaly_; i < anomalies_.size() && anomalies_[i].start_s <= t_s; ++i) {
    const double x = (t_s - anomalies_[i].start_s) / anomalies_[i].duration_s;
    if (x > 1.0) continue;
    e += anomalies_[i].peak_rad * 0.5 * (1.0 - std::cos(2.0 * kPi * x));
  }
  return e;
}

Eigen::Vector3d MagnetometerModel::Sample(const MotionState& state) {
  const Eigen::Matrix3d enu_to_case = mount_.transpose() * state.vehicle_to_enu.transpose();
  const Eigen::Vector3d hard_iron = config_.hard_iron_tesla + config_.extra_hard_iron_tesla;
  // The field in the case frame as mount^T (R^T F), in that order: the default data are
  // generated bit for bit from it (tools/make_default_datasets.sh).
  const Eigen::Vector3d m_case =
      mount_.transpose() * (state.vehicle_to_enu.transpose() * field_enu_);
  Eigen::Vector3d m = config_.soft_iron * m_case + hard_iron;
  last_disturbance_.setZero();
  last_anomaly_rad_ = 0.0;
  if (!noise_) return m;
  if (!anomalies_.empty()) {
    // The anomaly turns the field by -e about the vertical: the heading reads e too far left.
    last_anomaly_rad_ = AnomalyAt(state.t_s);
    const Eigen::Vector3d turned =
        Eigen::AngleAxisd(-last_anomaly_rad_, Eigen::Vector3d::UnitZ()) * field_enu_;
    last_disturbance_ = config_.soft_iron * (enu_to_case * (turned - field_enu_));
  }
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
