// Uses an installed nav: converts a VN-100 reading to the vehicle frame and builds solver options.
#include <iostream>

#include "nav/core/frames.h"
#include "nav/solvers/solver_settings.h"

int main() {
  const Eigen::Vector3d accel_vehicle =
      nav::SensorToVehicle(nav::SensorMounting::kForwardFrd, Eigen::Vector3d(0.0, 0.0, -9.8));
  const ceres::Solver::Options options = nav::solvers::MakeSolverOptions({});
  std::cout << accel_vehicle.z() << " " << options.max_num_iterations << "\n";
  return accel_vehicle.z() > 0.0 ? 0 : 1;
}
