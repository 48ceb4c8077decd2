// The simulator's ground truth (nav/sim/simulator.h) as the metrics' minimal Truth, and the errors
// of the closed-form constants against the simulated ones.
#pragma once

#include <functional>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/metrics.h"
#include "nav/sim/simulator.h"

namespace nav::metrics {

// Times relative to t0_ns (the estimate's origin); positions shifted into the estimate's GPS frame
// by gps_offset_enu_m (ENU of the estimate's first GPS fix in the simulator's frame: pass the
// true position minus error of that fix, or its measured position for a GPS-frame comparison).
Truth TruthFromSimulation(const sim::Truth& truth, TimeNs t0_ns,
                          const Eigen::Vector2d& gps_offset_enu_m);

// Closed-form constants against the simulated ones: soft-iron axis ratio sigma (the singular-value
// ratio of the soft-iron matrix' horizontal block), hard iron x/y [T], x_c [m] (mean and least
// squares), mean pitch against the mounting pitch [rad].
std::vector<ConstantError> ClosedFormConstantErrors(const closed_form::ClosedFormResult& result,
                                                    const sim::Truth& truth);

// ---- Accelerometer bias (docs/metrics.md, "Accelerometer bias against truth") ---------------

// Vehicle-to-ENU rotation of a truth sample: Rz(yaw) Ry(-pitch) Rx(roll), the simulator's.
Eigen::Matrix3d VehicleToEnu(const sim::TruthSample& sample);

// At every truth sample (times relative to t0_ns): the case x accelerometer's bias b_x [m/s^2]
// (the chip's, in the case axes) and what gravity adds to that axis,
//   gravity_x = g (R_v M e_x) . e_up   [m/s^2]   (= g sin(case pitch): road grade + mounting)
// with R_v the vehicle-to-ENU rotation and M the mount (case -> vehicle).
struct AccelBiasTruth {
  std::vector<double> t_s;
  std::vector<double> bias_x_mps2;
  std::vector<double> gravity_x_mps2;
};
AccelBiasTruth AccelBiasTruthSeries(const sim::Truth& truth, TimeNs t0_ns);

// RMS of estimate - truth at the truth times, the estimate (estimate_t_s, estimate) linearly
// interpolated; truth times outside the estimate's span are left out. NaN when none is left.
double RmsErrorAtTruthTimes(const std::vector<double>& estimate_t_s,
                            const std::vector<double>& estimate,
                            const std::vector<double>& truth_t_s, const std::vector<double>& truth);

// ---- Magnetometer heading (docs/metrics.md, "Magnetometer heading against truth") ------------

// The true 2D calibration of the horizontal components on level ground: with the case reading
// m = S M^T R^T f + h (S soft iron, M the mount, R vehicle-to-ENU, f the earth field, h hard iron),
// a level case reads m_xy = A u + c with u = (R_z^T f)_xy the horizontal field in the vehicle
// frame,
//   A = (S M^T)_xy,xy,   c = (h + S M^T (0, 0, f_up))_xy.
struct HorizontalMagTruth {
  Eigen::Vector2d center_tesla = Eigen::Vector2d::Zero();
  Eigen::Matrix2d map = Eigen::Matrix2d::Identity();
};
HorizontalMagTruth TrueHorizontalCalibration(const sim::TruthConstants& constants);

// For the heading error the calibration alone causes: at each truth sample whose time matches an
// IMU sample with a finite horizontal reading, the level-equivalent reading (what a level case
// with the same yaw, disturbance and noise would have read)
//   m_level = m - S M^T (R_v^T - R_z^T) f      [T, xy kept]
// and the yaw the true calibration gives from it, MagneticYawEnu(A^-1 (m_level - c)).
struct LevelMagSamples {
  std::vector<double> t_s;
  std::vector<Eigen::Vector2d> level_xy_tesla;
  std::vector<double> true_calibration_yaw_enu_rad;
};
LevelMagSamples LevelMagnetometerSamples(const sim::Truth& truth, TimeNs t0_ns,
                                         const std::vector<double>& imu_t_s,
                                         const std::vector<Eigen::Vector2d>& mag_xy_tesla);

// The samples i of `truth` for which keep(i) holds, every series cut alike.
Truth TruthSamplesWhere(const Truth& truth, const std::function<bool(std::size_t)>& keep);

// The truth restricted to the samples outside the simulator's magnetic disturbance bursts
// (mag_disturbance exactly zero); `truth` is TruthFromSimulation(sim_truth, ...), sample for
// sample.
Truth OutsideMagDisturbances(const Truth& truth, const sim::Truth& sim_truth);

}  // namespace nav::metrics
