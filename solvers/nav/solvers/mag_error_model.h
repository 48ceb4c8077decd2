// The magnetometer heading error model of the yaw and joint smoothers
// (docs/solvers/mag-error-model.md): white noise plus a first-order Gauss-Markov heading
// disturbance d_i, one error state per keyframe,
//   magnetic heading   r_i = wrap(psi_i - psi_mag_i - h - d_i) / sigma_w        (robust loss)
//   disturbance        r   = (d_{i+1} - phi d_i) / sqrt(q),  phi = exp(-dt / tau),
//                      q = sigma_d^2 (1 - phi^2)  (exact discretisation of dd/dt = -d / tau + w)
//   first state        d_0 / sigma_d
// so that a local anomaly of a few seconds (rails, bridges, parked cars) is a disturbance the gyro
// bridges, not a heading, while the magnetometer keeps its weight where there is no GPS.
// sigma_w, sigma_d and tau come from the data (FitMagErrorModel): the structure function of the
// magnetic heading residuals of a GPS-aided solve, or, without GPS, of the magnetometer against
// the integrated gyro.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <ceres/problem.h>

namespace nav::solvers {

struct MagErrorModel {
  // The white part per magnetic heading factor [rad]; NaN: the smoother's own sigma
  // (q_m / sqrt(dt_mag)).
  double white_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  // Stationary sigma of the Gauss-Markov disturbance [rad]; 0: no disturbance states.
  double sigma_rad = 0.0;
  double tau_s = 5.0;  // its correlation time [s]
  bool On() const { return sigma_rad > 0.0; }
  std::string Brief() const;  // "white" or "gauss-markov (white 2.1 deg, 7.9 deg, 4.2 s)"
};

// Throws nav::Error unless the model is off (sigma 0) or has sigma_rad > 0, tau_s > 0 and a
// white sigma NaN or > 0.
void CheckMagErrorModel(const MagErrorModel& model);

// The magnetic heading factor's sigma [rad]: the model's white sigma when it is on and given,
// else q_m / sqrt(dt_mag) (SampleSigma of the heading noise density).
double MagFactorSigma(const MagErrorModel& model, double density_rad_per_sqrt_hz,
                      double sample_interval_s);

// Keyframe i's factor of the disturbance chain on d (sized to the keyframes, not resized while
// the problem uses it): the prior d_0 ~ N(0, sigma_d^2) at i = 0, else the Gauss-Markov process
// (MagDisturbanceProcessResidual) from d_{i-1} over t_i - t_{i-1}. Calling it for i = 0, 1, ...
// in turn keeps the residual blocks in time order with the keyframes' own factors.
void AddMagDisturbanceFactor(ceres::Problem& problem, const std::vector<double>& keyframe_time_s,
                             const MagErrorModel& model, std::size_t i,
                             std::vector<double>* disturbance);

struct MagErrorFitSettings {
  // Lags of the structure function: log-spaced from one sample interval to max_lag_s.
  double max_lag_s = 60.0;
  int lags = 24;
  // Correlation times tried (log grid) [s].
  double min_tau_s = 0.5;
  double max_tau_s = 300.0;
  int taus = 60;
  // Differences larger than this are gross (a 2 pi slip, a wrong branch) and left out [rad].
  double max_difference_rad = 1.0;
  // Fewer residual pairs than this at the shortest lag: no fit.
  std::size_t min_pairs = 30;
  // Also fit a diffusion term q L (the integrated gyro's random walk, against the magnetometer).
  bool drift = false;
};

// What the fit found (NaN when it could not fit).
struct MagErrorFit {
  std::size_t samples = 0;
  double white_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  double sigma_rad = std::numeric_limits<double>::quiet_NaN();
  double tau_s = std::numeric_limits<double>::quiet_NaN();
  double drift_rad2_per_s = 0.0;                                      // settings.drift only
  double total_sigma_rad = std::numeric_limits<double>::quiet_NaN();  // sqrt(S at long lags)
  bool ok() const { return std::isfinite(sigma_rad) && std::isfinite(tau_s); }
  MagErrorModel Model() const;  // the fit as a model (off when not ok)
};

// The structure function S(L) = Var(e(t + L) - e(t)) / 2 of a heading error series e (times
// increasing, NaN skipped, differences wrapped) at lag L +- half_bin_s [rad^2]; NaN with fewer
// than min_pairs pairs. Differences are centred on their median (a gyro bias adds b L to each).
double HeadingStructureFunction(const std::vector<double>& time_s,
                                const std::vector<double>& error_rad, double lag_s,
                                double half_bin_s, const MagErrorFitSettings& settings);

// Fits S(L) = sigma_w^2 + sigma_d^2 (1 - exp(-L / tau)) (+ q L with settings.drift) over the
// lags by weighted least squares (relative errors), tau on a log grid and the others linear,
// non-negative. The series: magnetic heading residuals wrap(psi - psi_mag - h) at keyframes of a
// GPS-aided solve, or the magnetometer heading minus the integrated gyro (MagAgainstGyro).
MagErrorFit FitMagErrorModel(const std::vector<double>& time_s,
                             const std::vector<double>& error_rad,
                             const MagErrorFitSettings& settings);

// The magnetometer heading minus the integrated gyro at each sample, wrap(psi_mag_k - sum_{j<k}
// w_j dt_j) (NaN where psi_mag is NaN): the series whose structure shows the magnetometer's
// errors without GPS (the gyro's own error over a lag is its random walk and its bias times the
// lag, which the structure function's median centring removes).
std::vector<double> MagAgainstGyro(const std::vector<double>& time_s,
                                   const std::vector<double>& gyro_z_radps,
                                   const std::vector<double>& mag_yaw_enu_rad);

}  // namespace nav::solvers
