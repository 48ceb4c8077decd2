// Shared by the solver tests: a text file's contents, the RMS heading error of a yaw
// series against the simulator's truth, the simulated city drive (with its donuts), and the
// truth positions at the joint smoother's keyframes with the per-axis RMS of 2D errors.
#pragma once

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/core/frames.h"
#include "nav/geo/geodesy.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav::solvers::testing {

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// RMS of the heading error [deg] after removing its circular mean (the constant declination +
// mounting yaw, which a heading offset absorbs), over samples without a magnetic disturbance;
// yaw_of(k) is the yaw at IMU sample k (non-finite: skipped).
template <typename YawFn>
double HeadingRmsDeg(const sim::SimulatedDrive& sim, YawFn yaw_of) {
  std::vector<double> errors;
  double s = 0.0, c = 0.0;
  for (std::size_t k = 0; k < sim.truth.samples.size(); ++k) {
    const double yaw = yaw_of(k);
    if (!std::isfinite(yaw) || sim.truth.samples[k].mag_disturbance_tesla.norm() > 0.2e-6) continue;
    const double e = WrapAngle(yaw - sim.truth.samples[k].yaw_enu_rad);
    errors.push_back(e);
    s += std::sin(e), c += std::cos(e);
  }
  const double mean = std::atan2(s, c);
  double sum = 0.0;
  for (double e : errors) sum += WrapAngle(e - mean) * WrapAngle(e - mean);
  return std::sqrt(sum / errors.size()) * 180.0 / M_PI;
}

// The same for a per-sample series (shorter than the truth: the rest skipped).
inline double HeadingRmsDeg(const sim::SimulatedDrive& sim, const std::vector<double>& yaw) {
  return HeadingRmsDeg(sim, [&](std::size_t k) { return k < yaw.size() ? yaw[k] : NAN; });
}

// The simulated city drive of the solver tests: straights, turns, stops, a roundabout and a
// U-turn at 12-13 m/s, `laps` times.
inline sim::SimulatedDrive SimulateCity(const sim::SimulationConfig& config, int laps) {
  const std::string route =
      "yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\nstraight 300\nstop 10\n"
      "turn right 20 90\nstraight 200\nroundabout 12 90\nstraight 300\nuturn left 10\n"
      "straight 400\nstop 5\nlaps " +
      std::to_string(laps) + "\n";
  return sim::Simulate(config, sim::ParseRouteText(route, "city", 13.0));
}

// Donuts (DonutsRoute(circles, radius_m, speed_mps), seed `seed`) and the city drive above
// (`laps`, seed `seed` + 1) of the same car, the simulator's defaults otherwise.
struct DonutsAndCity {
  sim::SimulatedDrive donuts;
  sim::SimulatedDrive drive;
};
inline DonutsAndCity SimulateDonutsAndCity(std::uint64_t seed, int circles, double radius_m,
                                           double speed_mps, int laps) {
  sim::SimulationConfig config;
  config.seed = seed;
  DonutsAndCity out;
  out.donuts = sim::Simulate(config, sim::DonutsRoute(circles, radius_m, speed_mps));
  config.seed = seed + 1;
  out.drive = SimulateCity(config, laps);
  return out;
}

// Per-axis RMS [m] of a series of 2D errors.
inline double AxisRms(const std::vector<Eigen::Vector2d>& errors) {
  double sum = 0.0;
  for (const auto& e : errors) sum += e.squaredNorm();
  return std::sqrt(sum / (2.0 * static_cast<double>(errors.size())));
}

// The truth positions at the joint smoother's keyframes, in the pipeline's frame (ENU about the
// first GPS fix).
inline std::vector<Eigen::Vector2d> TruthAtKeyframes(const sim::SimulatedDrive& drive,
                                                     const pipeline::OptimiseResult& r) {
  const auto& k = drive.truth.constants;
  const LocalEnu sim_enu(k.origin_latitude_deg, k.origin_longitude_deg, k.origin_altitude_m);
  const LocalEnu gps_enu(r.gps_origin_lla.x(), r.gps_origin_lla.y(), r.gps_origin_lla.z());
  std::vector<Eigen::Vector2d> out;
  const auto& samples = drive.truth.samples;
  for (double t : r.joint.keyframe_time_s) {
    const auto index = static_cast<std::size_t>(std::lround(t / r.imu_dt_s));
    const Eigen::Vector3d lla =
        sim_enu.Reverse(samples[std::min(index, samples.size() - 1)].position_enu_m);
    out.push_back(gps_enu.Forward(lla.x(), lla.y(), lla.z()).head<2>());
  }
  return out;
}

}  // namespace nav::solvers::testing
