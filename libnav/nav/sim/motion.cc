#include "nav/sim/motion.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "nav/core/error.h"
#include "nav/core/units.h"

namespace nav::sim {
namespace {

constexpr double kPathNodeStepM = 0.5;  // grid of the integrated positions [m]
constexpr double kSettleDistanceM = 1e-6;
constexpr double kSettleSpeedMps = 1e-6;

// State of the driver filter: three lags x1..x3 and the path distance s.
struct FilterState {
  double s = 0.0;
  double x1 = 0.0;
  double x2 = 0.0;
  double x3 = 0.0;
};

// Exact propagation over tau with constant input u (e_i = x_i - u, x = tau/T, E = exp(-x)):
//   e1 <- e1 E, e2 <- (e2 + x e1) E, e3 <- (e3 + x e2 + x^2/2 e1) E,
//   s <- s + u tau + T [e3 (1-E) + e2 (1 - E(1+x)) + e1 (1 - E(1+x+x^2/2))].
FilterState Propagate(const FilterState& state, double u, double tau, double time_constant) {
  const double x = tau / time_constant;
  const double e = std::exp(-x);
  const double one_minus_e = -std::expm1(-x);
  const double e1 = state.x1 - u;
  const double e2 = state.x2 - u;
  const double e3 = state.x3 - u;
  FilterState next;
  next.x1 = u + e1 * e;
  next.x2 = u + (e2 + x * e1) * e;
  next.x3 = u + (e3 + x * e2 + 0.5 * x * x * e1) * e;
  next.s = state.s + u * tau +
           time_constant * (e3 * one_minus_e + e2 * (one_minus_e - x * e) +
                            e1 * (one_minus_e - e * (x + 0.5 * x * x)));
  return next;
}

// Euler-angle matrices (ENU / vehicle FLU).
Eigen::Matrix3d Attitude(double yaw, double pitch_nose_up, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-pitch_nose_up, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// m_i = max of x over [i, i + reach] (forward) or [i - reach, i] (backward), with a monotone deque.
std::vector<double> SlidingMaximum(const std::vector<double>& x, std::size_t reach, bool forward) {
  const std::size_t n = x.size();
  std::vector<double> out(n);
  std::deque<std::size_t> window;  // indices of decreasing values
  for (std::size_t step = 0; step < n; ++step) {
    const std::size_t j = forward ? n - 1 - step : step;
    while (!window.empty() && x[window.back()] <= x[j]) window.pop_back();
    window.push_back(j);
    while (forward ? window.front() > j + reach : window.front() + reach < j) window.pop_front();
    out[j] = x[window.front()];
  }
  return out;
}

}  // namespace

void RoadProfile::Evaluate(double d_m, double& value, double& rate, double& curvature) const {
  if (amplitude_rad == 0.0) {
    value = rate = curvature = 0.0;
    return;
  }
  const double w1 = 2.0 * kPi / wavelength_m;
  const double w2 = w1 / second_ratio;
  const double a1 = w1 * d_m + phase_rad;
  const double a2 = w2 * d_m + phase_rad + 1.1;
  value = amplitude_rad * (std::sin(a1) + std::sin(a2));
  rate = amplitude_rad * (w1 * std::cos(a1) + w2 * std::cos(a2));
  curvature = -amplitude_rad * (w1 * w1 * std::sin(a1) + w2 * w2 * std::sin(a2));
}

struct MotionGenerator::LegPlan {
  const Leg* leg = nullptr;
  double start_distance_m = 0.0;
  double start_s = 0.0;     // phase start time
  double duration_s = 0.0;  // until at rest
  // Planned speed on the arc-length grid and the planned time of each grid point.
  double plan_step_m = 0.0;
  std::vector<double> plan_v;
  std::vector<double> plan_t;
  // Integrated positions and unit tangents on the path grid.
  double node_step_m = 0.0;
  std::vector<Eigen::Vector3d> node_p;
  std::vector<Eigen::Vector3d> node_t;
  // Streaming state.
  std::size_t cursor = 0;  // planner interval of the last query
  long tick = 0;
  FilterState state;
  double tick_input = 0.0;
  MotionState start_rest;
  MotionState end_rest;

  // Planned distance at time t (constant acceleration between grid points).
  double PlannedDistance(double t) {
    if (t >= plan_t.back()) return leg->length_m;
    if (t <= 0.0) return 0.0;
    while (cursor + 2 < plan_t.size() && plan_t[cursor + 1] <= t) ++cursor;
    const double dt = plan_t[cursor + 1] - plan_t[cursor];
    const double a = dt > 0.0 ? (plan_v[cursor + 1] - plan_v[cursor]) / dt : 0.0;
    const double tau = t - plan_t[cursor];
    return std::min(cursor * plan_step_m + plan_v[cursor] * tau + 0.5 * a * tau * tau,
                    leg->length_m);
  }
  // Input held over tick k (called for k = 0, 1, 2, ... in turn): the planned distance of the
  // tick divided by its length, so the driven distance equals the planned one exactly.
  double TickInput(long k, double h) {
    const double end_distance = PlannedDistance((k + 1) * h);
    const double u = (end_distance - tick_start_distance) / h;
    tick_start_distance = end_distance;
    return u;
  }
  void Reset() {
    cursor = 0;
    tick = 0;
    tick_start_distance = 0.0;
    started = false;
    state = FilterState{};
  }
  double tick_start_distance = 0.0;
  bool started = false;
};

MotionGenerator::MotionGenerator(const Route& route, const MotionConfig& config, double lead_in_s)
    : config_(config) {
  if (route.legs.empty()) throw Error("simulator: the route has no legs");
  if (!(config.driver_time_constant_s > 0.0) || !(config.command_step_s > 0.0) ||
      !(config.max_accel_mps2 > 0.0) || !(config.max_brake_mps2 > 0.0) ||
      !(config.max_lateral_accel_mps2 > 0.0) || !(config.profile_step_m > 0.0)) {
    throw Error("simulator: motion limits, time constant and steps must be positive");
  }
  pitch_ = {config.road_pitch_amplitude_rad, config.road_pitch_wavelength_m, 0.37, 0.3};
  bank_ = {config.road_bank_amplitude_rad, config.road_bank_wavelength_m, 0.41, 2.0};
  plans_.resize(route.legs.size());
  double distance = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  const double h = config.command_step_s;
  const double tau_f = config.driver_time_constant_s;
  double time = lead_in_s + route.initial_dwell_s;
  phases_.push_back({0.0, time, -1});
  for (std::size_t l = 0; l < route.legs.size(); ++l) {
    LegPlan& plan = plans_[l];
    const Leg& leg = route.legs[l];
    plan.leg = &leg;
    plan.start_distance_m = distance;
    // Speed plan: limits, forward (acceleration) and backward (braking) passes.
    const std::size_t n = std::max<std::size_t>(
        2, static_cast<std::size_t>(std::ceil(leg.length_m / config.profile_step_m)));
    plan.plan_step_m = leg.length_m / n;
    // |k| per grid point, then its maximum within the lag distance on either side: the driven
    // speed trails the plan by 3 tau on average (with a tail), so in position the car is behind
    // the plan; the plan slows 5 tau v_max before a curve and speeds up 5 tau v_max after it.
    std::vector<double> curvature(n + 1);
    double cap = 0.0;
    for (std::size_t i = 0; i <= n; ++i) {
      const double s = i * plan.plan_step_m;
      double k = 0.0;
      for (double ds : {-0.5, 0.0, 0.5}) {
        k = std::max(k, std::abs(leg.Evaluate(s + ds * plan.plan_step_m).curvature_per_m));
      }
      curvature[i] = k;
      cap = std::max(cap, leg.SpeedLimitAt(s));
    }
    if (leg.direction < 0) cap = std::min(cap, config.max_reverse_speed_mps);
    const std::size_t reach = static_cast<std::size_t>(
        std::ceil(5.0 * config.driver_time_constant_s * cap / plan.plan_step_m));
    const std::vector<double> ahead = SlidingMaximum(curvature, reach, /*forward=*/true);
    const std::vector<double> behind = SlidingMaximum(curvature, reach, /*forward=*/false);
    std::vector<double> curvature_near(n + 1);
    for (std::size_t i = 0; i <= n; ++i) curvature_near[i] = std::max(ahead[i], behind[i]);
    std::vector<double> limit(n + 1);
    for (std::size_t i = 0; i <= n; ++i) {
      double v = leg.SpeedLimitAt(i * plan.plan_step_m);
      if (leg.direction < 0) v = std::min(v, config.max_reverse_speed_mps);
      const double k = curvature_near[i];
      if (k > 0.0) v = std::min(v, std::sqrt(config.max_lateral_accel_mps2 / k));
      limit[i] = v;
    }
    plan.plan_v.assign(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      plan.plan_v[i + 1] =
          std::min(limit[i + 1], std::sqrt(plan.plan_v[i] * plan.plan_v[i] +
                                           2.0 * config.max_accel_mps2 * plan.plan_step_m));
    }
    plan.plan_v[n] = 0.0;
    for (std::size_t i = n; i-- > 0;) {
      plan.plan_v[i] =
          std::min(plan.plan_v[i], std::sqrt(plan.plan_v[i + 1] * plan.plan_v[i + 1] +
                                             2.0 * config.max_brake_mps2 * plan.plan_step_m));
    }
    plan.plan_v[0] = 0.0;
    plan.plan_t.assign(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      // Constant acceleration between grid points: dt = 2 ds / (v_i + v_{i+1}).
      plan.plan_t[i + 1] =
          plan.plan_t[i] + 2.0 * plan.plan_step_m / (plan.plan_v[i] + plan.plan_v[i + 1]);
    }
    // Positions: p_{j+1} = p_j + integral of T over the node interval (3-point Gauss-Legendre).
    const std::size_t m = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(leg.length_m / kPathNodeStepM)));
    plan.node_step_m = leg.length_m / m;
    auto tangent = [&](double s) {
      double th, th_rate, th_curv;
      pitch_.Evaluate(distance + s, th, th_rate, th_curv);
      const double psi = leg.Evaluate(s).tangent_rad;
      return Eigen::Vector3d(std::cos(th) * std::cos(psi), std::cos(th) * std::sin(psi),
                             leg.direction * std::sin(th));
    };
    plan.node_p.resize(m + 1);
    plan.node_t.resize(m + 1);
    plan.node_p[0] = position;
    const double g = std::sqrt(0.6);
    for (std::size_t j = 0; j <= m; ++j) {
      const double s0 = j * plan.node_step_m;
      plan.node_t[j] = tangent(s0);
      if (j == m) break;
      const double half = 0.5 * plan.node_step_m;
      const double mid = s0 + half;
      plan.node_p[j + 1] =
          plan.node_p[j] + half * (5.0 / 9.0 * tangent(mid - g * half) + 8.0 / 9.0 * tangent(mid) +
                                   5.0 / 9.0 * tangent(mid + g * half));
    }
    position = plan.node_p[m];
    // Duration: run the driver filter until the leg is at rest.
    const double planned_end = plan.plan_t.back();
    long k = 0;
    FilterState state;
    plan.Reset();
    while (true) {
      state = Propagate(state, plan.TickInput(k, h), h, tau_f);
      ++k;
      if (k * h >= planned_end && leg.length_m - state.s < kSettleDistanceM &&
          std::abs(state.x3) < kSettleSpeedMps && std::abs(state.x2) < kSettleSpeedMps &&
          std::abs(state.x1) < kSettleSpeedMps) {
        break;
      }
    }
    plan.duration_s = k * h;
    plan.Reset();
    plan.start_s = time;
    phases_.push_back({time, time + plan.duration_s, static_cast<int>(l)});
    time += plan.duration_s;
    phases_.push_back({time, time + leg.dwell_after_s, -1});
    time += leg.dwell_after_s;
    distance += leg.length_m;
  }
  route_end_s_ = time;
  phases_.back().end_s = 1e300;
  // Rest states at each leg's start and end.
  for (LegPlan& plan : plans_) {
    FilterState rest;
    plan.state = rest;
    plan.start_rest = OnLeg(plan.start_s, plan);
    plan.state.s = plan.leg->length_m;
    plan.end_rest = OnLeg(plan.start_s + plan.duration_s, plan);
    plan.Reset();
  }
}

MotionGenerator::~MotionGenerator() = default;

MotionState MotionGenerator::Parked(double t_s) const {
  MotionState state =
      phase_ == 0 ? plans_.front().start_rest : plans_[phases_[phase_ - 1].leg].end_rest;
  state.t_s = t_s;
  state.moving = false;
  return state;
}

// Geometry at the filter state of `plan` (s, v = x3, a = (x2 - x3)/tau).
MotionState MotionGenerator::OnLeg(double t_s, LegPlan& plan) {
  const Leg& leg = *plan.leg;
  const double tau_f = config_.driver_time_constant_s;
  const double s = std::clamp(plan.state.s, 0.0, leg.length_m);
  const double v = plan.state.x3;
  const double a = (plan.state.x2 - plan.state.x3) / tau_f;
  const CurvePoint cp = leg.Evaluate(s);
  const double d = plan.start_distance_m + s;
  double th, th1, th2, ph, ph1, ph2;
  pitch_.Evaluate(d, th, th1, th2);
  bank_.Evaluate(d, ph, ph1, ph2);
  const double dir = leg.direction;
  const double psi_t = cp.tangent_rad;
  const double psi_v = dir > 0 ? psi_t : psi_t - kPi;
  const double cth = std::cos(th), sth = std::sin(th);
  const double cps = std::cos(psi_t), sps = std::sin(psi_t);
  const double k = cp.curvature_per_m;

  MotionState out;
  out.t_s = t_s;
  // Position: cubic Hermite between the integrated nodes.
  const std::size_t m = plan.node_p.size() - 1;
  std::size_t j = std::min(static_cast<std::size_t>(s / plan.node_step_m), m - 1);
  const double x = std::clamp((s - j * plan.node_step_m) / plan.node_step_m, 0.0, 1.0);
  const double x2 = x * x, x3 = x2 * x;
  out.position_enu_m = (2 * x3 - 3 * x2 + 1) * plan.node_p[j] +
                       (x3 - 2 * x2 + x) * plan.node_step_m * plan.node_t[j] +
                       (-2 * x3 + 3 * x2) * plan.node_p[j + 1] +
                       (x3 - x2) * plan.node_step_m * plan.node_t[j + 1];
  // T = dir * b_x, dT/ds; v_n = T v, a_n = T a + dT/ds v^2.
  const Eigen::Vector3d tangent(cth * cps, cth * sps, dir * sth);
  const Eigen::Vector3d tangent_rate(-sth * th1 * cps - cth * sps * k,
                                     -sth * th1 * sps + cth * cps * k, dir * cth * th1);
  out.velocity_enu_mps = tangent * v;
  out.accel_enu_mps2 = tangent * a + tangent_rate * v * v;
  out.yaw_enu_rad = psi_v;
  out.pitch_rad = th;
  out.roll_rad = ph;
  const double beta = -th;
  out.vehicle_to_enu = Attitude(psi_v, th, ph);
  // Euler rates and accelerations (d' = v).
  const double yaw_d = k * v;
  const double yaw_dd = cp.curvature_rate_per_m2 * v * v + k * a;
  const double beta_d = -th1 * v;
  const double beta_dd = -(th2 * v * v + th1 * a);
  const double roll_d = ph1 * v;
  const double roll_dd = ph2 * v * v + ph1 * a;
  const double sb = std::sin(beta), cb = std::cos(beta);
  const double sf = std::sin(ph), cf = std::cos(ph);
  // R = Rz(yaw) Ry(beta) Rx(roll): omega_b = [roll_d - yaw_d sb, beta_d cf + yaw_d cb sf,
  //                                          -beta_d sf + yaw_d cb cf].
  out.omega_radps = Eigen::Vector3d(roll_d - yaw_d * sb, beta_d * cf + yaw_d * cb * sf,
                                    -beta_d * sf + yaw_d * cb * cf);
  out.omega_dot_radps2 = Eigen::Vector3d(roll_dd - yaw_dd * sb - yaw_d * cb * beta_d,
                                         beta_dd * cf - beta_d * sf * roll_d + yaw_dd * cb * sf -
                                             yaw_d * sb * beta_d * sf + yaw_d * cb * cf * roll_d,
                                         -beta_dd * sf - beta_d * cf * roll_d + yaw_dd * cb * cf -
                                             yaw_d * sb * beta_d * cf - yaw_d * cb * sf * roll_d);
  out.speed_mps = dir * v;
  out.forward_accel_mps2 = dir * a;
  out.distance_m = d;
  out.moving = v != 0.0;
  return out;
}

MotionState MotionGenerator::At(double t_s) {
  while (t_s >= phases_[phase_].end_s && phase_ + 1 < phases_.size()) ++phase_;
  const Phase& phase = phases_[phase_];
  if (phase.leg < 0) return Parked(t_s);
  LegPlan& plan = plans_[phase.leg];
  const double h = config_.command_step_s;
  const double tau_f = config_.driver_time_constant_s;
  const double local = t_s - plan.start_s;
  if (!plan.started) {
    plan.tick_input = plan.TickInput(0, h);
    plan.started = true;
  }
  while ((plan.tick + 1) * h <= local) {
    plan.state = Propagate(plan.state, plan.tick_input, h, tau_f);
    ++plan.tick;
    plan.tick_input = plan.TickInput(plan.tick, h);
  }
  const FilterState saved = plan.state;
  plan.state = Propagate(saved, plan.tick_input, local - plan.tick * h, tau_f);
  MotionState out = OnLeg(t_s, plan);
  plan.state = saved;
  return out;
}

}  // namespace nav::sim
