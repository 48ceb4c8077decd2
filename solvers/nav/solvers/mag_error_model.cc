#include "nav/solvers/mag_error_model.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/strings.h"
#include "nav/signal/signal.h"
#include "nav/solvers/mag_error_factors.h"
#include "nav/solvers/priors.h"
#include "nav/solvers/solver_settings.h"

namespace nav::solvers {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Weighted least squares of S_m ~ sum_c x_c f_c(L_m) with x >= 0 (every subset of the columns
// tried, the best feasible kept: at most three columns); weights 1 / S_m (relative errors).
// Returns the weighted sum of squares (infinite when no subset fits).
double NonNegativeFit(const Eigen::MatrixXd& columns, const Eigen::VectorXd& s,
                      Eigen::VectorXd* x) {
  const auto n = columns.cols();
  double best = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd w = s.cwiseInverse();
  const Eigen::MatrixXd a = w.asDiagonal() * columns;
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(s.size());  // w .* s
  for (int mask = 1; mask < (1 << n); ++mask) {
    std::vector<int> free;
    for (int c = 0; c < n; ++c) {
      if (mask & (1 << c)) free.push_back(c);
    }
    Eigen::MatrixXd sub(a.rows(), static_cast<Eigen::Index>(free.size()));
    for (std::size_t c = 0; c < free.size(); ++c) {
      sub.col(static_cast<Eigen::Index>(c)) = a.col(free[c]);
    }
    const Eigen::VectorXd y = sub.colPivHouseholderQr().solve(b);
    if (!y.allFinite() || (y.array() < 0.0).any()) continue;
    const double cost = (sub * y - b).squaredNorm();
    if (cost < best) {
      best = cost;
      x->setZero(n);
      for (std::size_t c = 0; c < free.size(); ++c) (*x)(free[c]) = y(static_cast<Eigen::Index>(c));
    }
  }
  return best;
}

}  // namespace

std::string MagErrorModel::Brief() const {
  if (!On()) return "white";
  const std::string white =
      white_sigma_rad > 0.0 ? Fixed(white_sigma_rad * kRadToDeg, 1) + " deg" : "the density's";
  return "gauss-markov (white " + white + ", " + Fixed(sigma_rad * kRadToDeg, 1) + " deg, " +
         Fixed(tau_s, 1) + " s)";
}

void CheckMagErrorModel(const MagErrorModel& model) {
  if (model.sigma_rad == 0.0) return;
  if (!(model.sigma_rad > 0.0) || !(model.tau_s > 0.0) ||
      !(std::isnan(model.white_sigma_rad) || model.white_sigma_rad > 0.0)) {
    throw Error(
        "magnetometer error model: the disturbance sigma and correlation time must be positive "
        "and the white sigma positive (or not given)");
  }
}

double MagFactorSigma(const MagErrorModel& model, double density_rad_per_sqrt_hz,
                      double sample_interval_s) {
  if (model.On() && model.white_sigma_rad > 0.0) return model.white_sigma_rad;
  return SampleSigma(density_rad_per_sqrt_hz, sample_interval_s, "magnetic heading noise density");
}

void AddMagDisturbanceFactor(ceres::Problem& problem, const std::vector<double>& keyframe_time_s,
                             const MagErrorModel& model, std::size_t i,
                             std::vector<double>* disturbance) {
  std::vector<double>& d = *disturbance;
  if (i == 0) {
    problem.AddResidualBlock(
        GaussianPriorResidual<1>::Create(Eigen::Matrix<double, 1, 1>(0.0),
                                         Eigen::Matrix<double, 1, 1>(model.sigma_rad)),
        nullptr, &d[0]);
    return;
  }
  problem.AddResidualBlock(
      MagDisturbanceProcessResidual::Create(keyframe_time_s[i] - keyframe_time_s[i - 1],
                                            model.sigma_rad, model.tau_s),
      nullptr, &d[i - 1], &d[i]);
}

MagErrorModel MagErrorFit::Model() const {
  MagErrorModel model;
  if (!ok() || !(sigma_rad > 0.0)) return model;
  model.sigma_rad = sigma_rad;
  model.tau_s = tau_s;
  if (white_sigma_rad > 0.0) model.white_sigma_rad = white_sigma_rad;
  return model;
}

double HeadingStructureFunction(const std::vector<double>& t, const std::vector<double>& e,
                                double lag_s, double half_bin_s,
                                const MagErrorFitSettings& settings) {
  std::vector<double> d;
  for (std::size_t j = 0, k = 0; j < t.size(); ++j) {
    if (!std::isfinite(e[j])) continue;
    k = std::max(k, j + 1);
    while (k < t.size() && t[k] - t[j] < lag_s - half_bin_s) ++k;
    if (k == t.size()) break;
    if (t[k] - t[j] > lag_s + half_bin_s || !std::isfinite(e[k])) continue;
    const double difference = WrapAngle(e[k] - e[j]);
    if (std::abs(difference) <= settings.max_difference_rad) d.push_back(difference);
  }
  if (d.size() < settings.min_pairs) return std::numeric_limits<double>::quiet_NaN();
  const double median = signal::Median(d);
  double sum = 0.0;
  for (double x : d) sum += (x - median) * (x - median);
  return sum / static_cast<double>(d.size()) / 2.0;
}

// S(L) at log-spaced lags from the series' sample interval dt to max_lag_s, each bin +-max(dt/2,
// 5 % of L) wide; then for each tau of the grid the non-negative fit of (sigma_w^2, sigma_d^2
// [, q]) and the tau of the least weighted squares.
MagErrorFit FitMagErrorModel(const std::vector<double>& time_s,
                             const std::vector<double>& error_rad,
                             const MagErrorFitSettings& settings) {
  if (time_s.size() != error_rad.size()) {
    throw Error("magnetometer error fit: times and errors differ in length");
  }
  if (!(settings.max_lag_s > 0.0) || settings.lags < 3 || !(settings.min_tau_s > 0.0) ||
      !(settings.max_tau_s > settings.min_tau_s) || settings.taus < 2) {
    throw Error(
        "magnetometer error fit: the longest lag, shortest and longest correlation time must be "
        "positive (longest > shortest), with at least 3 lags and 2 correlation times");
  }
  MagErrorFit fit;
  fit.samples = signal::CountFinite(error_rad);
  const double dt = signal::MedianInterval(time_s);
  if (!(dt > 0.0) || !(settings.max_lag_s > dt)) return fit;
  std::vector<double> lags, values;
  for (int m = 0; m < settings.lags; ++m) {
    const double lag = dt * std::pow(settings.max_lag_s / dt, m / (settings.lags - 1.0));
    if (!lags.empty() && lag < lags.back() + 0.5 * dt) continue;  // the same bin again
    const double s =
        HeadingStructureFunction(time_s, error_rad, lag, std::max(0.5 * dt, 0.05 * lag), settings);
    if (!(s > 0.0)) continue;
    lags.push_back(lag);
    values.push_back(s);
  }
  if (lags.size() < 3) return fit;
  const auto rows = static_cast<Eigen::Index>(lags.size());
  const Eigen::VectorXd s = Eigen::Map<const Eigen::VectorXd>(values.data(), rows);
  double best = std::numeric_limits<double>::infinity();
  for (int g = 0; g < settings.taus; ++g) {
    const double tau = settings.min_tau_s *
                       std::pow(settings.max_tau_s / settings.min_tau_s, g / (settings.taus - 1.0));
    Eigen::MatrixXd columns(rows, settings.drift ? 3 : 2);
    for (Eigen::Index m = 0; m < rows; ++m) {
      const double lag = lags[static_cast<std::size_t>(m)];
      columns(m, 0) = 1.0;
      columns(m, 1) = -std::expm1(-lag / tau);
      if (settings.drift) columns(m, 2) = lag;
    }
    Eigen::VectorXd x;
    const double cost = NonNegativeFit(columns, s, &x);
    if (!(cost < best)) continue;
    best = cost;
    fit.white_sigma_rad = std::sqrt(x(0));
    fit.sigma_rad = std::sqrt(x(1));
    fit.tau_s = tau;
    fit.drift_rad2_per_s = settings.drift ? x(2) : 0.0;
  }
  fit.total_sigma_rad = std::sqrt(values.back());
  return fit;
}

std::vector<double> MagAgainstGyro(const std::vector<double>& time_s,
                                   const std::vector<double>& gyro_z_radps,
                                   const std::vector<double>& mag_yaw_enu_rad) {
  if (gyro_z_radps.size() != time_s.size() || mag_yaw_enu_rad.size() != time_s.size()) {
    throw Error("magnetometer against gyro: the series differ in length");
  }
  std::vector<double> out(time_s.size());
  double integrated = 0.0;
  for (std::size_t k = 0; k < time_s.size(); ++k) {
    if (k > 0) integrated += gyro_z_radps[k - 1] * (time_s[k] - time_s[k - 1]);
    out[k] = WrapAngle(mag_yaw_enu_rad[k] - integrated);
  }
  return out;
}

}  // namespace nav::solvers
