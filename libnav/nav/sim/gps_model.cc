#include "nav/sim/gps_model.h"

#include <algorithm>
#include <cmath>

#include "nav/core/error.h"
#include "nav/sim/random_streams.h"

namespace nav::sim {
namespace {
constexpr double kHdopTimeS = 300.0;
constexpr double kMinHdop = 0.6;
}  // namespace

GpsModel::GpsModel(const GpsConfig& config, bool errors, std::uint64_t seed, double duration_s)
    : config_(config),
      errors_(errors),
      outages_(config.outages),
      noise_rng_(MakeStream(seed, Stream::kGpsNoise)),
      event_rng_(MakeStream(seed, Stream::kGpsEvents)) {
  if (!(config.rate_hz > 0.0)) throw Error("simulator: the GPS rate must be positive");
  for (double t = kGpsFirstFixS; t <= duration_s;
       t = kGpsFirstFixS + static_cast<double>(stamps_.size()) / config.rate_hz) {
    stamps_.push_back(t);
  }
  if (errors_ && config.outage_rate_per_hour > 0.0) {
    std::exponential_distribution<double> gap(config.outage_rate_per_hour / 3600.0);
    for (double t = gap(event_rng_); t < duration_s; t += gap(event_rng_)) {
      outages_.push_back({t, config.outage_duration_s});
    }
  }
  if (errors_) {
    for (int i = 0; i < 3; ++i) bias_[i] = config.bias_sigma_m * normal_(noise_rng_);
  }
}

bool GpsModel::InOutage(double t_s) const {
  return std::any_of(outages_.begin(), outages_.end(), [t_s](const GpsOutage& outage) {
    return t_s >= outage.start_s && t_s < outage.start_s + outage.duration_s;
  });
}

GpsSample GpsModel::Next(std::size_t k) {
  GpsSample sample;
  const double dt = 1.0 / config_.rate_hz;
  sample.emitted = !InOutage(stamps_[k]);
  if (!errors_) {
    sample.hdop = config_.hdop;
  } else {
    // Draw every number whether or not the fix is emitted, so events do not shift the noise.
    const double rho = std::exp(-dt / config_.bias_time_s);
    const double gain = std::sqrt(1.0 - rho * rho);
    if (k > 0) {
      for (int i = 0; i < 3; ++i)
        bias_[i] = rho * bias_[i] + config_.bias_sigma_m * gain * normal_(noise_rng_);
    }
    const double rho_h = std::exp(-dt / kHdopTimeS);
    hdop_offset_ = rho_h * hdop_offset_ +
                   config_.hdop_wander * std::sqrt(1.0 - rho_h * rho_h) * normal_(noise_rng_);
    sample.hdop = std::max(kMinHdop, config_.hdop + hdop_offset_);
    Eigen::Vector3d white(normal_(noise_rng_), normal_(noise_rng_), normal_(noise_rng_));
    white *= sample.hdop * config_.white_sigma_m;
    white.z() *= config_.vertical_factor;
    Eigen::Vector3d bias = bias_;
    bias.z() *= config_.vertical_factor;
    sample.error_enu_m = bias + white;
    const double outlier_draw = uniform_(event_rng_);
    const Eigen::Vector2d jump(normal_(event_rng_), normal_(event_rng_));
    if (outlier_draw < config_.outlier_probability) {
      sample.outlier = true;
      sample.error_enu_m.head<2>() += config_.outlier_sigma_m * jump;
    }
    if (uniform_(event_rng_) < config_.dropout_probability) sample.emitted = false;
  }
  sample.satellites = std::clamp(static_cast<int>(std::floor(19.5 - 6.0 * sample.hdop)), 4, 14);
  return sample;
}

}  // namespace nav::sim
