// The magnetometer: Earth's field rotated into the sensor case, distorted, disturbed and noisy.
//   m_enu  = B [cos(I) sin(D), cos(I) cos(D), -sin(I)]   (B magnitude, I inclination, D
//   declination) m_case = M^T R_nb^T m_enu                             (case FLU axes, M the
//   mounting rotation) m      = W m_case + h + d(t) + sigma_d n,  sigma_d = density * sqrt(f_s)
// W is the symmetric soft-iron matrix, h the hard-iron offset, d(t) the sum of active bursts
// d_j(t) = A u_j (1 - cos(2 pi (t - t_j) / T)) / 2 for t in [t_j, t_j + T] (Poisson start times,
// random unit directions u_j). The calibration that undoes it is m_case = W^-1 (m - h).
// Local anomalies (MagnetometerConfig::anomaly_*) turn the horizontal field: m_enu is replaced by
// Rz(-e(t)) m_enu, e(t) = sum_j A_j (1 - cos(2 pi (t - t_j) / T_j)) / 2, so that a magnetic
// heading reads the true heading + e(t) (e > 0: counter-clockwise, ENU). h includes the extra
// hard iron of the drive (extra_hard_iron_tesla).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "nav/sim/motion.h"
#include "nav/sim/sim_config.h"

namespace nav::sim {

// Earth's field in ENU [T].
Eigen::Vector3d EarthFieldEnu(const MagnetometerConfig& config);

class MagnetometerModel {
 public:
  MagnetometerModel(const MagnetometerConfig& config, bool noise, std::uint64_t seed,
                    const Eigen::Matrix3d& mount, double rate_hz, double duration_s);

  // Reading in tesla (case FLU axes); calls must not go back in time.
  Eigen::Vector3d Sample(const MotionState& state);
  // The disturbance in the last reading [T]: the bursts' and the anomaly's field change.
  const Eigen::Vector3d& last_disturbance() const { return last_disturbance_; }
  // The heading error e(t) of the last reading's local anomaly [rad].
  double last_anomaly_rad() const { return last_anomaly_rad_; }

 private:
  struct Burst {
    double start_s;
    Eigen::Vector3d direction;
  };
  MagnetometerConfig config_;
  bool noise_;
  Eigen::Matrix3d mount_;
  Eigen::Vector3d field_enu_;
  double sigma_;
  std::vector<Burst> bursts_;
  std::size_t first_burst_ = 0;
  struct Anomaly {
    double start_s;
    double duration_s;
    double peak_rad;
  };
  std::vector<Anomaly> anomalies_;
  std::size_t first_anomaly_ = 0;
  double max_anomaly_duration_s_ = 0.0;
  double AnomalyAt(double t_s);
  Eigen::Vector3d last_disturbance_ = Eigen::Vector3d::Zero();
  double last_anomaly_rad_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace nav::sim
