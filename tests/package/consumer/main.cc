// Uses an installed nav: converts a VN-100 reading to the vehicle frame, builds solver options and
// parses a GPS mode of the optimised chain.
#include <iostream>

#include "nav/core/frames.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/solvers/solver_settings.h"

int main() {
  const Eigen::Vector3d accel_vehicle =
      nav::SensorToVehicle(nav::SensorMounting::kForwardFrd, Eigen::Vector3d(0.0, 0.0, -9.8));
  const ceres::Solver::Options options = nav::solvers::MakeSolverOptions({});
  const bool outages = nav::pipeline::ParseGpsMode("outages") == nav::solvers::GpsMode::kOutages;
  std::cout << accel_vehicle.z() << " " << options.max_num_iterations << " " << outages << "\n";
  return accel_vehicle.z() > 0.0 && outages ? 0 : 1;
}
