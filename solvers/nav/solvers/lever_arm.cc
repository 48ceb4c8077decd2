#include "nav/solvers/lever_arm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <Eigen/LU>

#include "nav/core/error.h"
#include "nav/signal/signal.h"

namespace nav::solvers {

std::vector<LeverArmSample> LeverArmSamplesFromSeries(const std::vector<double>& time_s,
                                                      const std::vector<double>& yaw_rate_radps,
                                                      const std::vector<double>& forward_speed_mps,
                                                      const std::vector<double>& lateral_accel_mps2,
                                                      int half_window) {
  return LeverArmSamplesFromSeries(time_s, yaw_rate_radps, forward_speed_mps, lateral_accel_mps2,
                                   std::vector<double>(time_s.size(), 0.0), half_window);
}

namespace {

// Running trapezoid integral of x over t: I[0] = 0, I[i+1] = I[i] + (x[i] + x[i+1]) / 2 dt_i,
// with the count of intervals touching a non-finite sample in bad[] (those add nothing).
struct RunningIntegral {
  RunningIntegral(const std::vector<double>& t, const std::vector<double>& x)
      : sum(signal::CumulativeTrapezoid(t, x)), bad(t.size(), 0) {
    for (std::size_t i = 1; i < t.size(); ++i) {
      bad[i] = bad[i - 1] + (std::isfinite(x[i]) && std::isfinite(x[i - 1]) ? 0 : 1);
    }
  }
  // Mean of x over [t[a], t[b]] (NaN when a non-finite sample is inside).
  double Mean(const std::vector<double>& t, std::size_t a, std::size_t b) const {
    if (bad[b] != bad[a]) return std::numeric_limits<double>::quiet_NaN();
    return (sum[b] - sum[a]) / (t[b] - t[a]);
  }
  std::vector<double> sum;
  std::vector<std::size_t> bad;
};

}  // namespace

std::vector<LeverArmSample> LeverArmSamplesFromSeries(const std::vector<double>& time_s,
                                                      const std::vector<double>& yaw_rate_radps,
                                                      const std::vector<double>& forward_speed_mps,
                                                      const std::vector<double>& lateral_accel_mps2,
                                                      const std::vector<double>& forward_accel_mps2,
                                                      int half_window) {
  const std::size_t n = time_s.size();
  if (yaw_rate_radps.size() != n || forward_speed_mps.size() != n ||
      lateral_accel_mps2.size() != n || forward_accel_mps2.size() != n) {
    throw Error(
        "lever arm: time, yaw rate, speed, lateral and forward accel series differ in length");
  }
  if (half_window < 1) throw Error("lever arm: derivative half window must be at least 1");
  for (std::size_t k = 1; k < n; ++k) {
    if (!(time_s[k] >= time_s[k - 1])) {
      throw Error("lever arm: times must increase (sample " + std::to_string(k) + ")");
    }
  }
  std::vector<double> turn(n);
  for (std::size_t k = 0; k < n; ++k) turn[k] = yaw_rate_radps[k] * forward_speed_mps[k];
  const RunningIntegral lateral(time_s, lateral_accel_mps2), forward(time_s, forward_accel_mps2),
      centripetal(time_s, turn);
  std::vector<LeverArmSample> samples;
  const std::size_t h = static_cast<std::size_t>(half_window);
  for (std::size_t k = h; k + h < n; ++k) {
    const std::size_t a = k - h, b = k + h;
    if (!(time_s[b] > time_s[a])) {
      throw Error("lever arm: times must increase (sample " + std::to_string(k) + ")");
    }
    LeverArmSample sample;
    sample.yaw_rate_radps = yaw_rate_radps[k];
    // omegadot[k] = (omega[k+h] - omega[k-h]) / (t[k+h] - t[k-h]): the window mean of omegadot,
    // so every other term is the window mean too (the same filter on both sides).
    sample.yaw_accel_radps2 = (yaw_rate_radps[b] - yaw_rate_radps[a]) / (time_s[b] - time_s[a]);
    sample.forward_speed_mps = forward_speed_mps[k];
    sample.lateral_accel_mps2 = lateral.Mean(time_s, a, b);
    sample.forward_accel_mps2 = forward.Mean(time_s, a, b);
    sample.yaw_rate_speed_mps2 = centripetal.Mean(time_s, a, b);
    samples.push_back(sample);
  }
  return samples;
}

namespace {

// g times the trapezoid integral of w, minus its centred mean over +-half_s (clipped at the ends).
std::vector<double> HighPassedIntegral(const std::vector<double>& t, const std::vector<double>& w,
                                       double half_s, double gravity) {
  const std::size_t n = t.size();
  const std::vector<double> angle = signal::CumulativeTrapezoid(t, w);
  std::vector<double> out(n, 0.0);
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) prefix[k + 1] = prefix[k] + angle[k];
  for (std::size_t k = 0, lo = 0, hi = 0; k < n; ++k) {
    while (t[k] - t[lo] > half_s) ++lo;
    while (hi < n && t[hi] - t[k] <= half_s) ++hi;
    out[k] = gravity * (angle[k] - (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo));
  }
  return out;
}

}  // namespace

void AddRoadTiltRegressors(const std::vector<double>& time_s,
                           const std::vector<double>& gyro_x_radps,
                           const std::vector<double>& gyro_z_radps, int half_window,
                           double highpass_half_s, double gravity_mps2,
                           std::vector<LeverArmSample>* samples) {
  AddRoadTiltRegressors(time_s, gyro_x_radps, gyro_z_radps, {}, half_window, highpass_half_s,
                        gravity_mps2, samples);
}

void AddRoadTiltRegressors(const std::vector<double>& time_s,
                           const std::vector<double>& gyro_x_radps,
                           const std::vector<double>& gyro_z_radps,
                           const std::vector<double>& road_gravity_mps2, int half_window,
                           double highpass_half_s, double gravity_mps2,
                           std::vector<LeverArmSample>* samples) {
  const std::size_t n = time_s.size();
  const std::size_t h = static_cast<std::size_t>(std::max(half_window, 1));
  if (gyro_x_radps.size() != n || gyro_z_radps.size() != n ||
      (!road_gravity_mps2.empty() && road_gravity_mps2.size() != n) ||
      samples->size() != (n > 2 * h ? n - 2 * h : 0)) {
    throw Error("lever arm: road-tilt gyro series and samples differ in length");
  }
  RequirePositive(highpass_half_s, "lever arm road-tilt high-pass half window");
  const RunningIntegral roll(
      time_s, HighPassedIntegral(time_s, gyro_x_radps, highpass_half_s, gravity_mps2));
  const RunningIntegral heading(
      time_s, HighPassedIntegral(time_s, gyro_z_radps, highpass_half_s, gravity_mps2));
  std::vector<double> turn_gravity(n, 0.0);
  for (std::size_t k = 0; k < n && !road_gravity_mps2.empty(); ++k) {
    if (std::isfinite(road_gravity_mps2[k]))
      turn_gravity[k] = gyro_z_radps[k] * road_gravity_mps2[k];
  }
  const RunningIntegral grade(time_s,
                              HighPassedIntegral(time_s, turn_gravity, highpass_half_s, 1.0));
  for (std::size_t j = 0; j < samples->size(); ++j) {
    (*samples)[j].roll_gravity_mps2 = roll.Mean(time_s, j, j + 2 * h);
    (*samples)[j].heading_gravity_mps2 = heading.Mean(time_s, j, j + 2 * h);
    (*samples)[j].grade_turn_mps2 = grade.Mean(time_s, j, j + 2 * h);
  }
}

double LateralAccelLeft(const LeverArmResult& fit, const LeverArmSample& sample) {
  return sample.lateral_accel_mps2 - fit.b_y_mps2 - fit.kappa * sample.forward_accel_mps2 -
         sample.yaw_rate_speed_mps2 - sample.yaw_accel_radps2 * fit.x_c_m;
}

namespace {

// Huber/Cauchy influence psi(r) = rho'(r^2) r and its slope psi'(r) for the whitened residual r
// (the loss as Ceres applies it: rho(s) with s = r^2).
void Influence(const ceres::LossFunction* loss, double r, double* psi, double* slope) {
  if (loss == nullptr) {
    *psi = r, *slope = 1.0;
    return;
  }
  double rho[3];
  loss->Evaluate(r * r, rho);
  *psi = rho[1] * r;
  *slope = std::max(rho[1] + 2.0 * rho[2] * r * r, 0.0);  // d(rho'(r^2) r)/dr
}

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Sandwich covariance B^-1 S B^-1 of the M-estimator with a Bartlett-kernel (Newey-West)
// long-run score variance over `lags` neighbours; rows are the whitened Jacobians j_i of all six
// parameters, r the whitened residuals; the covariance is of the `free` ones (indices into the
// six, in that order). Returns false when B is singular.
bool SandwichCovariance(const std::vector<Vector6d>& rows, const std::vector<double>& r,
                        const ceres::LossFunction* loss, int lags, const std::vector<int>& free,
                        Eigen::MatrixXd* covariance, Eigen::MatrixXd* naive_bread) {
  const std::size_t n = rows.size();
  std::vector<Vector6d> score(n);
  Matrix6d bread = Matrix6d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    double psi = 0.0, slope = 0.0;
    Influence(loss, r[i], &psi, &slope);
    score[i] = psi * rows[i];
    bread += slope * rows[i] * rows[i].transpose();
  }
  // Bartlett-kernel long-run variance as overlapping block sums (the two are the same estimator
  // up to end effects): with B_t = sum_{i=t}^{t+L} s_i over the N - L windows,
  //   S = N / ((N - L) (L + 1)) sum_t B_t B_t^T,
  // O(N) with a running sum instead of O(N L) lagged products.
  const std::size_t window = std::min<std::size_t>(static_cast<std::size_t>(lags) + 1, n);
  Vector6d block = Vector6d::Zero();
  for (std::size_t i = 0; i < window; ++i) block += score[i];
  Matrix6d meat = block * block.transpose();
  for (std::size_t t = 1; t + window <= n; ++t) {
    block += score[t + window - 1] - score[t - 1];
    meat += block * block.transpose();
  }
  const double windows = static_cast<double>(n - window + 1);
  meat *= static_cast<double>(n) / (windows * static_cast<double>(window));
  const Eigen::Index p = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd b(p, p), m(p, p);
  for (Eigen::Index i = 0; i < p; ++i) {
    for (Eigen::Index j = 0; j < p; ++j)
      b(i, j) = bread(free[i], free[j]), m(i, j) = meat(free[i], free[j]);
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(b);
  if (!lu.isInvertible()) return false;
  *naive_bread = lu.inverse();
  *covariance = *naive_bread * m * *naive_bread;
  return true;
}

// The fit with the per-sample sigma [m/s^2] of the residuals (the loss' scale).
LeverArmResult FitLeverArm(const std::vector<LeverArmSample>& samples,
                           const LeverArmOptions& options, double sigma) {
  LeverArmResult result;
  result.noise_sigma_mps2 = sigma;
  result.x_c_m = options.initial_x_c_m;
  result.b_y_mps2 = options.initial_b_y_mps2;
  result.kappa = 0.0;
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options.loss));  // shared
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<ceres::ResidualBlockId> data_blocks;
  std::vector<const LeverArmSample*> used;
  bool have_forward = false, have_tilt = false, have_grade = false;
  for (const auto& sample : samples) {
    const bool finite =
        std::isfinite(sample.yaw_rate_radps) && std::isfinite(sample.yaw_accel_radps2) &&
        std::isfinite(sample.forward_speed_mps) && std::isfinite(sample.lateral_accel_mps2) &&
        std::isfinite(sample.forward_accel_mps2) && std::isfinite(sample.yaw_rate_speed_mps2) &&
        std::isfinite(sample.roll_gravity_mps2) && std::isfinite(sample.heading_gravity_mps2) &&
        std::isfinite(sample.grade_turn_mps2);
    if (!finite || std::abs(sample.forward_speed_mps) < options.min_speed_mps) continue;
    data_blocks.push_back(problem.AddResidualBlock(
        LateralAccelResidual::Create(sample, sigma), loss.get(), &result.x_c_m, &result.b_y_mps2,
        &result.kappa, result.road_tilt.data(), &result.grade_turn));
    used.push_back(&sample);
    have_forward = have_forward || sample.forward_accel_mps2 != 0.0;
    have_tilt = have_tilt || sample.roll_gravity_mps2 != 0.0 || sample.heading_gravity_mps2 != 0.0;
    have_grade = have_grade || sample.grade_turn_mps2 != 0.0;
  }
  result.samples_used = data_blocks.size();
  if (result.samples_used < 4) {
    throw Error("lever arm: " + std::to_string(result.samples_used) +
                " usable samples (moving faster than " + std::to_string(options.min_speed_mps) +
                " m/s); need at least 4");
  }
  const bool with_kappa = options.estimate_mount_yaw && have_forward;
  if (!with_kappa) problem.SetParameterBlockConstant(&result.kappa);
  const bool with_tilt = options.estimate_road_tilt && have_tilt;
  if (!with_tilt) problem.SetParameterBlockConstant(result.road_tilt.data());
  const bool with_grade = with_tilt && have_grade;
  if (!with_grade) problem.SetParameterBlockConstant(&result.grade_turn);
  ceres::Solve(MakeSolverOptions(options.solver), &problem, &result.summary);
  if (!result.summary.IsSolutionUsable()) {
    throw Error("lever arm fit failed: " + result.summary.message);
  }
  std::vector<double> leftover;  // unweighted residuals [m/s^2]
  leftover.reserve(used.size());
  for (const LeverArmSample* s : used) {
    double residual = 0.0;
    LateralAccelResidual{*s, 1.0}(&result.x_c_m, &result.b_y_mps2, &result.kappa,
                                  result.road_tilt.data(), &result.grade_turn, &residual);
    leftover.push_back(residual);
  }
  result.residual_robust_sigma_mps2 = signal::RobustSigmaAboutZero(leftover);
  // The free parameters' columns of (x_c, b_y, kappa, t_0, t_1, t_2).
  std::vector<int> free = {0, 1};
  if (with_kappa) free.push_back(2);
  if (with_tilt) free.push_back(3), free.push_back(4);
  if (with_grade) free.push_back(5);
  const double n = static_cast<double>(result.samples_used);
  result.variance_factor = 2.0 * result.summary.final_cost / (n - static_cast<double>(free.size()));
  std::vector<ParameterBlockInfo> blocks = {
      {&result.x_c_m, {"x_c"}, {options.x_c_tolerance_m}},
      {&result.b_y_mps2, {"b_y"}, {options.b_y_tolerance_mps2}}};
  if (with_kappa) blocks.push_back({&result.kappa, {"kappa"}, {options.kappa_tolerance}});
  if (with_tilt) {
    blocks.push_back({result.road_tilt.data(),
                      {"road_tilt_roll", "road_tilt_heading"},
                      {options.road_tilt_tolerance, options.road_tilt_tolerance}});
  }
  if (with_grade)
    blocks.push_back({&result.grade_turn, {"grade_turn"}, {options.road_tilt_tolerance}});
  result.observability = AnalyseObservability(problem, blocks, data_blocks, result.variance_factor);
  result.x_c_ci95_low_m = result.x_c_ci95_high_m = std::numeric_limits<double>::quiet_NaN();
  if (!result.observability.AllObservable()) {
    result.covariance_message = "covariance withheld; " + result.observability.message;
    return result;
  }
  // Whitened residuals and Jacobian rows of the free parameters (the model is linear:
  // j = -(omegadot, 1, x_obs, R_phi, R_psi, R_p) / sigma).
  std::vector<Vector6d> rows;
  std::vector<double> r;
  rows.reserve(used.size()), r.reserve(used.size());
  for (const LeverArmSample* s : used) {
    double residual = 0.0;
    LateralAccelResidual{*s, sigma}(&result.x_c_m, &result.b_y_mps2, &result.kappa,
                                    result.road_tilt.data(), &result.grade_turn, &residual);
    r.push_back(residual);
    Vector6d row;
    row << s->yaw_accel_radps2, 1.0, s->forward_accel_mps2, s->roll_gravity_mps2,
        s->heading_gravity_mps2, s->grade_turn_mps2;
    rows.push_back(-row / sigma);
  }
  const int lags =
      static_cast<int>(std::lround(options.hac_bandwidth_s / options.sample_interval_s));
  Eigen::MatrixXd covariance, naive;
  if (!SandwichCovariance(rows, r, loss.get(), lags, free, &covariance, &naive)) {
    result.covariance_message = "sandwich covariance: singular information matrix";
    return result;
  }
  result.covariance = Eigen::Matrix2d(covariance.topLeftCorner<2, 2>());
  // d theta / d c_i = psi'(r_i) B^-1 j_i / sigma (implicit function theorem on the estimating
  // equation sum_i psi(r_i) j_i = 0 with dr_i / dc_i = -1 / sigma), its (x_c, b_y) part.
  result.centripetal_influence.assign(samples.size(), Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < used.size(); ++i) {
    double psi = 0.0, slope = 0.0;
    Influence(loss.get(), r[i], &psi, &slope);
    Eigen::VectorXd j(free.size());
    for (std::size_t c = 0; c < free.size(); ++c) j(c) = rows[i](free[c]);
    result.centripetal_influence[static_cast<std::size_t>(used[i] - samples.data())] =
        (slope / sigma) * (naive * j).head<2>();
  }
  if (with_kappa) result.kappa_sigma = std::sqrt(covariance(2, 2));
  if (with_tilt) {
    const Eigen::Index at = with_kappa ? 3 : 2;  // t_0's column among the free parameters
    result.road_tilt_sigma =
        Eigen::Vector2d(std::sqrt(covariance(at, at)), std::sqrt(covariance(at + 1, at + 1)));
  }
  const double x_c_sigma = std::sqrt(covariance(0, 0));
  result.x_c_sandwich_sigma_m = x_c_sigma;
  result.x_c_sigma_inflation = x_c_sigma / std::sqrt(result.variance_factor * naive(0, 0));
  result.x_c_ci95_low_m = result.x_c_m - 1.96 * x_c_sigma;
  result.x_c_ci95_high_m = result.x_c_m + 1.96 * x_c_sigma;
  result.covariance_message =
      "ok (Newey-West sandwich, bandwidth " + std::to_string(options.hac_bandwidth_s) + " s)";
  return result;
}

}  // namespace

// The loss' scale from the data (estimate_noise_sigma): the datasheet density leaves out the
// car's vibration (the residuals scatter 10-20x wider on the simulated and real drives), which
// put the Huber threshold inside the noise and made the fit a least-absolute-deviation one. So
// sigma := max(datasheet sigma, 1.4826 median |residual|) and refit, until sigma changes by less
// than 10 % (at most noise_sigma_passes refits): Huber's M-estimator with a concurrent scale. The
// sandwich covariance does not depend on sigma's level, only on which samples the loss clips.
LeverArmResult EstimateLeverArm(const std::vector<LeverArmSample>& samples,
                                const LeverArmOptions& options) {
  const double datasheet_sigma =
      SampleSigma(options.accel_noise_density_mps2_per_sqrt_hz, options.sample_interval_s,
                  "lateral accelerometer noise density");
  RequirePositive(options.hac_bandwidth_s, "lever arm Newey-West bandwidth");
  if (options.noise_sigma_passes < 0) {
    throw Error("lever arm noise sigma passes must be 0 (datasheet sigma) or more");
  }
  LeverArmResult result = FitLeverArm(samples, options, datasheet_sigma);
  for (int pass = 0; pass < options.noise_sigma_passes; ++pass) {
    const double sigma = std::max(datasheet_sigma, result.residual_robust_sigma_mps2);
    if (!std::isfinite(sigma) || std::abs(sigma / result.noise_sigma_mps2 - 1.0) < 0.1) break;
    result = FitLeverArm(samples, options, sigma);
  }
  return result;
}

Eigen::MatrixXd LeverArmSpeedSensitivity(const std::vector<double>& time_s,
                                         const std::vector<double>& yaw_rate_radps, int half_window,
                                         const LeverArmResult& fit) {
  const std::size_t n = time_s.size();
  const std::size_t h = static_cast<std::size_t>(std::max(half_window, 1));
  if (yaw_rate_radps.size() != n ||
      fit.centripetal_influence.size() != (n > 2 * h ? n - 2 * h : 0)) {
    throw Error("lever arm speed sensitivity: series, samples and influences differ in length");
  }
  Eigen::MatrixXd sensitivity = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 2);
  for (std::size_t i = 0; i < fit.centripetal_influence.size(); ++i) {
    const Eigen::Vector2d& u = fit.centripetal_influence[i];
    if (u.isZero()) continue;
    // Window [a, b] = [i, i + 2h]: c_i = sum_{k=a}^{b-1} (omega_k v_k + omega_{k+1} v_{k+1}) dt_k
    // / (2 (t_b - t_a)).
    const std::size_t a = i, b = i + 2 * h;
    const double scale = 0.5 / (time_s[b] - time_s[a]);
    for (std::size_t k = a; k < b; ++k) {
      const double dt = time_s[k + 1] - time_s[k];
      sensitivity.row(static_cast<Eigen::Index>(k)) += (scale * dt * yaw_rate_radps[k]) * u;
      sensitivity.row(static_cast<Eigen::Index>(k + 1)) += (scale * dt * yaw_rate_radps[k + 1]) * u;
    }
  }
  return sensitivity;
}

void AddSpeedCovariance(const Eigen::Matrix2d& speed_covariance, LeverArmResult* fit) {
  if (!fit->covariance) return;
  fit->speed_covariance = speed_covariance;
  *fit->covariance += speed_covariance;
  const double sigma = std::sqrt((*fit->covariance)(0, 0));
  fit->x_c_ci95_low_m = fit->x_c_m - 1.96 * sigma;
  fit->x_c_ci95_high_m = fit->x_c_m + 1.96 * sigma;
  std::ostringstream message;
  message << "; with the speed's propagated sigma(x_c) " << std::sqrt(speed_covariance(0, 0))
          << " m (sandwich " << fit->x_c_sandwich_sigma_m << " m)";
  fit->covariance_message += message.str();
}

double LeverArmMeanOfRatio(const std::vector<LeverArmSample>& samples, double min_abs_yaw_accel) {
  double sum = 0.0;
  int count = 0;
  for (const auto& s : samples) {
    if (!(std::abs(s.yaw_accel_radps2) > min_abs_yaw_accel)) continue;
    sum += (s.lateral_accel_mps2 - s.yaw_rate_speed_mps2) / s.yaw_accel_radps2;
    ++count;
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace nav::solvers
