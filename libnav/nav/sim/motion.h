// Car-like motion along a Route: the true state of the vehicle (rotation centre, rear axle) at any
// time, with consistent derivatives.
//
// Speed: each leg is planned from rest to rest on an arc-length grid: v(s) <= min(limit(s),
// sqrt(a_lat / |k(s)|)), forward pass v_{i+1}^2 <= v_i^2 + 2 a_acc ds, backward pass with a_brake
// (constant acceleration between grid points). That planned speed, averaged over each command
// step h (so the distance is kept exactly), drives three cascaded first-order lags (the driver):
//   x1' = (u - x1)/tau, x2' = (x1 - x2)/tau, x3' = (x2 - x3)/tau, s' = x3,
// propagated in closed form. The driven path speed v = x3 is C2, its acceleration
// a = (x2 - x3)/tau and all outputs are exact for the held input. A leg ends when
// |L - s| < 1e-6 m and v < 1e-6 m/s (the state is then set to rest at s = L).
//
// Geometry (3D): the vehicle's x axis is b_x = [cos(th) cos(psi_v), cos(th) sin(psi_v), sin(th)],
// psi_v the vehicle yaw (path tangent psi, + pi when reversing), th the road pitch (nose up),
// phi the road bank (roll, right side down). Attitude R_nb = Rz(psi_v) Ry(-th) Rx(phi).
// Position p(s) = p0 + integral of T ds, T = dir * b_x (Gauss-Legendre on a 0.5 m grid, cubic
// Hermite between), velocity v_n = T v, acceleration a_n = T a + (dT/ds) v^2,
// yaw rate psi_dot = k v, pitch rate th_dot = th'(d) v, roll rate phi_dot = phi'(d) v (d the
// travelled distance), and body rates from the Euler rates (motion.cc).
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nav/sim/route.h"
#include "nav/sim/sim_config.h"

namespace nav::sim {

// The true state of the vehicle's reference point (rotation centre) at one time.
struct MotionState {
  double t_s = 0.0;                                          // since the recording started
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();  // reference point
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_enu_mps2 = Eigen::Vector3d::Zero();  // kinematic (no gravity)
  double yaw_enu_rad = 0.0;  // vehicle x axis from east, counter-clockwise (not wrapped)
  double pitch_rad = 0.0;    // nose up positive
  double roll_rad = 0.0;     // right side down positive
  Eigen::Matrix3d vehicle_to_enu = Eigen::Matrix3d::Identity();  // R_nb
  Eigen::Vector3d omega_radps = Eigen::Vector3d::Zero();         // body rates, vehicle frame
  Eigen::Vector3d omega_dot_radps2 = Eigen::Vector3d::Zero();    // their derivative
  double speed_mps = 0.0;           // signed forward speed u (negative when reversing)
  double forward_accel_mps2 = 0.0;  // du/dt
  double distance_m = 0.0;          // travelled so far
  bool moving = false;
};

// Road pitch and bank as functions of travelled distance (sums of two sinusoids).
struct RoadProfile {
  double amplitude_rad = 0.0;
  double wavelength_m = 1.0;
  double second_ratio = 0.37;
  double phase_rad = 0.0;
  // Value, first and second derivative with respect to distance.
  void Evaluate(double d_m, double& value, double& rate, double& curvature) const;
};

class MotionGenerator {
 public:
  MotionGenerator(const Route& route, const MotionConfig& config, double lead_in_s);
  ~MotionGenerator();
  MotionGenerator(const MotionGenerator&) = delete;
  MotionGenerator& operator=(const MotionGenerator&) = delete;

  // Time at which the last leg has come to rest (plus its dwell) [s].
  double route_duration_s() const { return route_end_s_; }
  // The state at t_s; successive calls must not go back in time. After the route the vehicle is
  // parked at the end.
  MotionState At(double t_s);

 private:
  struct LegPlan;
  struct Phase {
    double start_s;
    double end_s;
    int leg;  // -1 for parked
  };
  MotionState Parked(double t_s) const;
  MotionState OnLeg(double t_s, LegPlan& plan);

  const MotionConfig config_;
  RoadProfile pitch_;
  RoadProfile bank_;
  std::vector<LegPlan> plans_;
  std::vector<Phase> phases_;
  std::size_t phase_ = 0;
  double route_end_s_ = 0.0;
  MotionState last_;  // state at the end of the previous leg (for parking)
};

}  // namespace nav::sim
