// The GPS receiver: 1 Hz fixes of the rotation centre (the antenna is taken to be above it), with
// latency, HDOP-scaled noise, a wandering bias, multipath outliers, dropouts and outages.
//   stamp t_k = 0.4 s + k / rate, position p(t_k - latency) + e_k, per horizontal axis
//   e_k = b_k + HDOP_k sigma_w n + (outlier: N(0, sigma_o^2) with probability p_o)
//   b_{k+1} = rho b_k + sigma_b sqrt(1 - rho^2) n,  rho = exp(-dt / tau_b)
//   HDOP_k = max(0.6, HDOP + c_k), c_k Gauss-Markov (sigma hdop_wander, tau 300 s)
// Vertical errors are vertical_factor times the horizontal ones. Satellites reported:
// clamp(floor(19.5 - 6 HDOP), 4, 14). A fix inside an outage or dropped is not emitted.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "nav/sim/sim_config.h"

namespace nav::sim {

constexpr double kGpsFirstFixS = 0.4;

struct GpsSample {
  bool emitted = false;  // false: dropped or in an outage
  bool outlier = false;
  double hdop = 0.0;
  int satellites = 0;
  Eigen::Vector3d error_enu_m = Eigen::Vector3d::Zero();  // measured - true
};

class GpsModel {
 public:
  GpsModel(const GpsConfig& config, bool errors, std::uint64_t seed, double duration_s);

  // Stamps of every fix the receiver would produce [s since the start].
  const std::vector<double>& stamps_s() const { return stamps_; }
  // The k-th fix's errors (call for k = 0, 1, 2, ... in turn).
  GpsSample Next(std::size_t k);

 private:
  bool InOutage(double t_s) const;
  GpsConfig config_;
  bool errors_;
  std::vector<double> stamps_;
  std::vector<GpsOutage> outages_;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
  double hdop_offset_ = 0.0;
  std::mt19937_64 noise_rng_, event_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace nav::sim
