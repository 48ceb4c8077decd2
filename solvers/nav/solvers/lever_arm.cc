#include "nav/solvers/lever_arm.h"

#include <cmath>
#include <limits>
#include <memory>

#include <ceres/problem.h>

#include "nav/core/error.h"

namespace nav::solvers {

std::vector<LeverArmSample> LeverArmSamplesFromSeries(const std::vector<double>& time_s,
                                                      const std::vector<double>& yaw_rate_radps,
                                                      const std::vector<double>& forward_speed_mps,
                                                      const std::vector<double>& lateral_accel_mps2,
                                                      int half_window) {
  const std::size_t n = time_s.size();
  if (yaw_rate_radps.size() != n || forward_speed_mps.size() != n ||
      lateral_accel_mps2.size() != n) {
    throw Error("lever arm: time, yaw rate, speed and lateral accel series differ in length");
  }
  if (half_window < 1) throw Error("lever arm: derivative half window must be at least 1");
  std::vector<LeverArmSample> samples;
  const std::size_t h = static_cast<std::size_t>(half_window);
  for (std::size_t k = h; k + h < n; ++k) {
    const double dt = time_s[k + h] - time_s[k - h];
    if (!(dt > 0.0)) {
      throw Error("lever arm: times must increase (sample " + std::to_string(k) + ")");
    }
    LeverArmSample sample;
    sample.yaw_rate_radps = yaw_rate_radps[k];
    // omegadot[k] = (omega[k+h] - omega[k-h]) / (t[k+h] - t[k-h])
    sample.yaw_accel_radps2 = (yaw_rate_radps[k + h] - yaw_rate_radps[k - h]) / dt;
    sample.forward_speed_mps = forward_speed_mps[k];
    sample.lateral_accel_mps2 = lateral_accel_mps2[k];
    samples.push_back(sample);
  }
  return samples;
}

LeverArmResult EstimateLeverArm(const std::vector<LeverArmSample>& samples,
                                const LeverArmOptions& options) {
  const double sigma =
      SampleSigma(options.accel_noise_density_mps2_per_sqrt_hz, options.sample_interval_s,
                  "lateral accelerometer noise density");
  LeverArmResult result;
  result.x_c_m = options.initial_x_c_m;
  result.b_y_mps2 = options.initial_b_y_mps2;
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options.loss));  // shared
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<ceres::ResidualBlockId> data_blocks;
  for (const auto& sample : samples) {
    const bool finite =
        std::isfinite(sample.yaw_rate_radps) && std::isfinite(sample.yaw_accel_radps2) &&
        std::isfinite(sample.forward_speed_mps) && std::isfinite(sample.lateral_accel_mps2);
    if (!finite || std::abs(sample.forward_speed_mps) < options.min_speed_mps) continue;
    data_blocks.push_back(problem.AddResidualBlock(LateralAccelResidual::Create(sample, sigma),
                                                   loss.get(), &result.x_c_m, &result.b_y_mps2));
  }
  result.samples_used = data_blocks.size();
  if (result.samples_used < 3) {
    throw Error("lever arm: " + std::to_string(result.samples_used) +
                " usable samples (moving faster than " + std::to_string(options.min_speed_mps) +
                " m/s); need at least 3");
  }
  ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (!result.summary.IsSolutionUsable()) {
    throw Error("lever arm fit failed: " + result.summary.message);
  }
  const double n = static_cast<double>(result.samples_used);
  result.variance_factor = 2.0 * result.summary.final_cost / (n - 2.0);
  result.observability =
      AnalyseObservability(problem,
                           {{&result.x_c_m, {"x_c"}, {options.x_c_tolerance_m}},
                            {&result.b_y_mps2, {"b_y"}, {options.b_y_tolerance_mps2}}},
                           data_blocks, result.variance_factor);
  const auto covariance =
      TangentCovariance(problem, {&result.x_c_m, &result.b_y_mps2}, &result.covariance_message);
  result.x_c_ci95_low_m = result.x_c_ci95_high_m = std::numeric_limits<double>::quiet_NaN();
  if (covariance && result.observability.AllObservable()) {
    result.covariance = Eigen::Matrix2d(*covariance * result.variance_factor);
    const double half_width = 1.96 * std::sqrt((*result.covariance)(0, 0));
    result.x_c_ci95_low_m = result.x_c_m - half_width;
    result.x_c_ci95_high_m = result.x_c_m + half_width;
    result.covariance_message = "ok";
  } else {
    result.covariance_message =
        (covariance ? std::string("covariance withheld") : result.covariance_message) + "; " +
        result.observability.message;
  }
  return result;
}

double LeverArmMeanOfRatio(const std::vector<LeverArmSample>& samples, double min_abs_yaw_accel) {
  double sum = 0.0;
  int count = 0;
  for (const auto& s : samples) {
    if (!(std::abs(s.yaw_accel_radps2) > min_abs_yaw_accel)) continue;
    sum += (s.lateral_accel_mps2 - s.yaw_rate_radps * s.forward_speed_mps) / s.yaw_accel_radps2;
    ++count;
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace nav::solvers
