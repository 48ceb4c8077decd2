// The GPS error model of the joint smoother chosen from the data (docs/solvers/gps-error-model.md,
// "GPS error states"): white (independent fixes), Gauss-Markov with given sigma / tau, or auto:
// whether the GPS error is time-correlated, its white sigma, bias sigma and correlation time found
// from the residuals of the white solve and from solves with GPS error states, then solved with
// them.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "nav/solvers/joint_smoother.h"

namespace nav::solvers {

enum class GpsErrorModel { kWhite, kGaussMarkov, kAuto };

// white, gauss-markov or auto; throws nav::Error otherwise.
GpsErrorModel ParseGpsErrorModel(const std::string& name);

// The white solve's GPS residuals r_j = z_j - GpsReadingAt(t_j) of the fixes the smoother used
// (see AnalyseGpsResiduals).
struct GpsResidualStatistics {
  std::size_t fixes = 0;  // residuals
  std::size_t pairs = 0;  // consecutive pairs at most max_pair_gap_intervals apart
  // The robust scale of r_j / HDOP_j per axis (1.4826 MAD) [m].
  double residual_sigma_m = std::numeric_limits<double>::quiet_NaN();
  // The structure function S(L) = Var(r_{j+L} - r_j) / 2 per axis fitted as a HDOP^2 + q L over
  // the short lags (structure_lags_s): the white sigma at HDOP 1 sqrt(a) [m] and the slow
  // error's diffusion q = sigma_b^2 / tau [m^2/s].
  double white_sigma_m = std::numeric_limits<double>::quiet_NaN();
  double diffusion_m2_per_s = std::numeric_limits<double>::quiet_NaN();
  // Lag-one correlation of r_j / HDOP_j (winsorised at 4 robust sigma) and the value above
  // which it counts as correlated for this many pairs.
  double lag1_correlation = std::numeric_limits<double>::quiet_NaN();
  double threshold = std::numeric_limits<double>::quiet_NaN();
  bool Correlated() const { return lag1_correlation > threshold && diffusion_m2_per_s > 0.0; }
};

struct GpsErrorModelSettings {
  GpsErrorModel model = GpsErrorModel::kWhite;
  double bias_sigma_m = 0.0;  // gauss-markov: the given model
  double bias_tau_s = 120.0;
  // Consecutive fixes further apart than this many fix intervals (the median interval, at least
  // 1 s) are no lag-one pair.
  double max_pair_gap_intervals = 1.5;
  // Lag-one correlation above max(min_correlation, significance / sqrt(pairs)): correlated.
  double min_correlation = 0.2;
  double significance = 5.0;
  // Lags of the structure-function fit [s] (in fix intervals, bins +-0.5 wide, when the fixes are
  // sparser than 1 Hz): short enough that the IMU-driven trajectory does not follow a slow error
  // over them.
  std::vector<double> structure_lags_s = {1.0, 2.0, 3.0, 4.0, 5.0};
  // A fitted white sigma below this [m] (repeated fixes of a stationary receiver, an intercept
  // at or below 0) is not used: the configured gps_sigma_m stays the white part.
  double min_white_sigma_m = 0.05;
  // auto, correlated: the correlation time maximising the evidence (EvidenceTau in the .cc),
  // searched from start_tau_s by factors of 2 within [min_tau_s, max_tau_s] [s].
  double start_tau_s = 60.0;
  double min_tau_s = 4.0;
  double max_tau_s = 3600.0;
  // The search's solves stop at this relative change of the cost (Ceres' function tolerance),
  // never tighter than the final solve's, which runs to the solver settings' own tolerances.
  // Not looser than 1e-6 (nav optimise's default): at 1e-5 the solves stop short enough to move
  // the log evidence by about one unit, as much as grid points differ (the simulated city drive's
  // tau went from 321 s to 82 s).
  double search_tolerance = 1e-6;
  // true: only the search's first correlation time is solved; the others' evidence is that of
  // the Gauss-Newton model about the first one's solution (JointSmootherResult::
  // log_evidence without a solve: one Jacobian and one factorisation each), about 1.1 s of
  // CPU less on the simulated 15-minute drive. Off by default: the evidence is flat over long
  // correlation times and the model's minima, closer to the converged solves than the solves
  // stopped at the search tolerance, move tau there (docs/solvers/gps-error-model.md, "The
  // linearised search"). false: each is solved, warm-started from the last.
  bool search_linearised = false;
};

// One correlation time tried by auto and the log evidence of its solve
// (JointSmootherResult::log_evidence).
struct TauEvidence {
  double tau_s = 0.0;
  double log_evidence = std::numeric_limits<double>::quiet_NaN();
};

// What the model is and how it was found, for the user (stdout, summary.txt, the comparison).
struct GpsErrorModelEstimate {
  std::string requested = "white";  // the settings' model
  std::string chosen = "white";     // white or gauss-markov
  GpsResidualStatistics residuals;  // of the white solve (auto only)
  double white_sigma_m = std::numeric_limits<double>::quiet_NaN();  // per axis at HDOP 1
  double bias_sigma_m = 0.0;                                        // per axis, 0 when white
  double bias_tau_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<TauEvidence> evidence;  // auto, correlated: the correlation times tried
  int passes = 0;                     // solves with error states made by auto
  std::string Describe() const;       // one line
  std::string Brief() const;          // "white" or "gauss-markov (bias 1.32 m, 62 s)"
};

// Residual statistics of `joint` against the fixes it used (GPS mode, outages of `options`).
GpsResidualStatistics AnalyseGpsResiduals(const JointSmootherResult& joint,
                                          const std::vector<PlanarGpsFix>& gps,
                                          const JointSmootherOptions& options,
                                          const GpsErrorModelSettings& settings);

// Throws nav::Error on bad settings (sigma, tau, passes, thresholds).
void CheckGpsErrorModelSettings(const GpsErrorModelSettings& settings);

// Applies the model to `options` (white: its gps_sigma_m alone; gauss-markov: the given sigma_b,
// tau) and, for auto, starts from `*joint`, the solve with `*options` as given (white), and
// re-solves with error states when the residuals are correlated: `*options` and `*joint` are then
// the final model's. White GPS costs no further solve.
GpsErrorModelEstimate ApplyGpsErrorModel(const GpsErrorModelSettings& settings,
                                         const JointSmootherInput& input,
                                         JointSmootherOptions* options, JointSmootherResult* joint);

}  // namespace nav::solvers
