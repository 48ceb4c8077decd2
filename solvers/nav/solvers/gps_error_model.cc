#include "nav/solvers/gps_error_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/signal/signal.h"
#include "nav/solvers/evidence_search.h"

namespace nav::solvers {

namespace {

struct TimedResidual {
  double time_s;
  Eigen::Vector2d r_m;  // z - PositionReportedAt: the fix's whole error against the solve
  double hdop;          // 1 where missing
};

// The fixes the smoother used (GPS mode, outages, inside the keyframes' span), as residuals of
// the solve's position (error states left out), in time order.
std::vector<TimedResidual> UsedResiduals(const JointSmootherResult& joint,
                                         const std::vector<PlanarGpsFix>& gps,
                                         const JointSmootherOptions& options) {
  std::vector<TimedResidual> out;
  if (options.solve.gps_mode == GpsMode::kNone || joint.keyframe_time_s.empty()) return out;
  for (const PlanarGpsFix& fix : gps) {
    const double t = fix.time_s - joint.Global(JointGlobal::kGpsLatency);
    const bool withheld =
        options.solve.gps_mode == GpsMode::kOutages &&
        std::any_of(options.solve.outages.begin(), options.solve.outages.end(),
                    [&](const TimeWindow& w) { return t >= w.start_s && t <= w.end_s; });
    if (withheld || !fix.enu_m.allFinite() || t < joint.keyframe_time_s.front() ||
        t > joint.keyframe_time_s.back()) {
      continue;
    }
    const double hdop = std::isfinite(fix.hdop) && fix.hdop > 0.0 ? fix.hdop : 1.0;
    out.push_back({fix.time_s, fix.enu_m - joint.PositionReportedAt(fix.time_s), hdop});
  }
  std::sort(out.begin(), out.end(),
            [](const TimedResidual& a, const TimedResidual& b) { return a.time_s < b.time_s; });
  return out;
}

// Both axes' components of a list of 2D values, pooled.
std::vector<double> Components(const std::vector<Eigen::Vector2d>& v) {
  std::vector<double> out;
  for (const auto& x : v) out.push_back(x.x()), out.push_back(x.y());
  return out;
}

// Least-squares line y = a + b x; false with fewer than two distinct x.
bool FitLine(const std::vector<double>& x, const std::vector<double>& y, double* a, double* b) {
  const double n = static_cast<double>(x.size());
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
  }
  const double det = n * sxx - sx * sx;
  if (x.size() < 2 || !(det > 0.0)) return false;
  *b = (n * sxy - sx * sy) / det;
  *a = (sy - *b * sx) / n;
  return true;
}

// Var(r_{j+L} - r_j) / 2 per axis over the residual pairs lag_s +- half_bin_s apart (robust:
// 1.4826 MAD of the differences, squared), in *hdop_sq the pairs' mean (h_j^2 + h_k^2) / 2 (the
// white part's variance is sigma_w^2 times it) and in *mean_lag_s their mean time apart (the
// lag the value belongs to when the fixes are irregular); NaN with fewer than 10 pairs.
double StructureFunction(const std::vector<TimedResidual>& r, double lag_s, double half_bin_s,
                         double* hdop_sq, double* mean_lag_s) {
  std::vector<double> d;
  double sum_hdop_sq = 0.0, sum_lag = 0.0;
  for (std::size_t j = 0, k = 0; j < r.size(); ++j) {
    k = std::max(k, j);
    while (k < r.size() && r[k].time_s - r[j].time_s < lag_s - half_bin_s) ++k;
    if (k == r.size()) break;
    if (r[k].time_s - r[j].time_s > lag_s + half_bin_s) continue;
    d.push_back(r[k].r_m.x() - r[j].r_m.x());
    d.push_back(r[k].r_m.y() - r[j].r_m.y());
    sum_hdop_sq += (r[j].hdop * r[j].hdop + r[k].hdop * r[k].hdop) / 2.0;
    sum_lag += r[k].time_s - r[j].time_s;
  }
  if (d.size() < 20) return std::numeric_limits<double>::quiet_NaN();
  const auto pairs = static_cast<double>(d.size() / 2);
  *hdop_sq = sum_hdop_sq / pairs;
  *mean_lag_s = sum_lag / pairs;
  const double sigma = signal::RobustSigmaAboutMedian(d);
  return sigma * sigma / 2.0;
}

// S(L) = sigma_w^2 H(L) + q L over the lags (H the pairs' mean HDOP^2): the line
// S / H = sigma_w^2 + q L / H, L each bin's mean lag; leaves the outputs as they are when it
// cannot be fitted. The lags and the bins' half width (0.5) are in units of `interval_s`.
void FitStructure(const std::vector<TimedResidual>& r, const std::vector<double>& lags,
                  double interval_s, double* white_sigma_m, double* diffusion_m2_per_s) {
  std::vector<double> x, y;
  for (double lag : lags) {
    double hdop_sq = 1.0, mean_lag_s = 0.0;
    const double value =
        StructureFunction(r, lag * interval_s, 0.5 * interval_s, &hdop_sq, &mean_lag_s);
    if (std::isfinite(value)) x.push_back(mean_lag_s / hdop_sq), y.push_back(value / hdop_sq);
  }
  double a = 0.0, q = 0.0;
  if (!FitLine(x, y, &a, &q)) return;
  *white_sigma_m = std::sqrt(std::max(a, 0.0));
  *diffusion_m2_per_s = q;
}

}  // namespace

GpsErrorModel ParseGpsErrorModel(const std::string& name) {
  if (name == "white") return GpsErrorModel::kWhite;
  if (name == "gauss-markov") return GpsErrorModel::kGaussMarkov;
  if (name == "auto") return GpsErrorModel::kAuto;
  throw Error("unknown --gps-error-model '" + name + "': expected white, gauss-markov or auto");
}

void CheckGpsErrorModelSettings(const GpsErrorModelSettings& s) {
  if (s.model == GpsErrorModel::kGaussMarkov && !(s.bias_sigma_m > 0.0 && s.bias_tau_s > 0.0)) {
    throw Error(
        "GPS error model gauss-markov: the bias sigma (--gps-bias-sigma, metres) and correlation "
        "time (--gps-bias-tau, seconds) must be positive");
  }
  const auto positive = [](const std::vector<double>& lags) {
    return lags.size() >= 2 &&
           std::all_of(lags.begin(), lags.end(), [](double v) { return v > 0; });
  };
  if (!(s.max_pair_gap_intervals > 0.0) || !(s.min_correlation > 0.0 && s.min_correlation < 1.0) ||
      !(s.significance > 0.0) || !(s.min_white_sigma_m > 0.0) || !positive(s.structure_lags_s) ||
      !(s.min_tau_s > 0.0 && s.start_tau_s >= s.min_tau_s && s.max_tau_s >= s.start_tau_s) ||
      !(s.search_tolerance > 0.0 && s.search_tolerance < 1.0)) {
    throw Error(
        "GPS error model auto: the pair gap, significance and minimum white sigma must be "
        "positive, the minimum correlation in (0, 1), the structure lags at least two positive "
        "values (seconds), the correlation times 0 < minimum <= start <= maximum (seconds), and "
        "the search tolerance in (0, 1)");
  }
}

// Residuals r_j = z_j - p(t_j) of a white solve hold the white error w_j (sigma_w HDOP_j) and
// what the trajectory left of a slow error b_j: r_j = w_j + b_j - e(t_j). Over a few seconds the
// IMU-driven trajectory error e barely changes, so for short lags L the structure function
// S(L) = Var(r_{j+L} - r_j) / 2 = sigma_w^2 HDOP^2 + sigma_b^2 (1 - exp(-L / tau))
//      ~ sigma_w^2 HDOP^2 + q L,  q = sigma_b^2 / tau (Gauss-Markov; 0 for a white GPS),
// each lag's S robust (1.4826 MAD of the differences): a line fit over 1-5 s gives sigma_w
// (intercept) and q (slope). On the simulated drives S follows the GPS error's own up to ~5 s
// and falls below it by 8-10 s, where the trajectory begins to follow the slow error: tau and
// sigma_b are not in these residuals separately. White GPS gives residuals r_j / HDOP_j with a
// lag-one correlation rho ~ N(0, 1 / n) (slightly negative: the smoother follows some of the
// noise); a slow error gives rho well above it, so rho > max(min_correlation, significance /
// sqrt(n)) and q > 0 is "correlated".
GpsResidualStatistics AnalyseGpsResiduals(const JointSmootherResult& joint,
                                          const std::vector<PlanarGpsFix>& gps,
                                          const JointSmootherOptions& options,
                                          const GpsErrorModelSettings& settings) {
  GpsResidualStatistics stats;
  const std::vector<TimedResidual> r = UsedResiduals(joint, gps, options);
  stats.fixes = r.size();
  std::vector<Eigen::Vector2d> all;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  // The lags and the pair gap in fix intervals when the fixes are sparser than 1 Hz (0.5 Hz, the
  // 0.78 Hz receivers with gaps): the median interval, at least 1 s.
  std::vector<double> stamps;
  for (const TimedResidual& t : r) stamps.push_back(t.time_s);
  const double interval_s = std::max(1.0, signal::MedianInterval(stamps));
  for (std::size_t j = 0; j < r.size(); ++j) {
    all.push_back(r[j].r_m / r[j].hdop);
    if (j + 1 < r.size() &&
        r[j + 1].time_s - r[j].time_s <= settings.max_pair_gap_intervals * interval_s) {
      pairs.emplace_back(j, j + 1);
    }
  }
  stats.pairs = pairs.size();
  if (pairs.size() < 3) return stats;
  stats.residual_sigma_m = signal::RobustSigmaAboutMedian(Components(all));
  FitStructure(r, settings.structure_lags_s, interval_s, &stats.white_sigma_m,
               &stats.diffusion_m2_per_s);
  // rho = sum c_j . c_{j+1} / sqrt(sum |c_j|^2 sum |c_{j+1}|^2), c = r - median(r) per axis
  // clipped to +-4 sigma (an outlier fix would otherwise dominate both sums).
  std::vector<double> ex, ny;
  for (const auto& v : all) ex.push_back(v.x()), ny.push_back(v.y());
  const Eigen::Vector2d centre(signal::Median(ex), signal::Median(ny));
  const double clip = 4.0 * stats.residual_sigma_m;
  auto c = [&](std::size_t j) { return (all[j] - centre).cwiseMax(-clip).cwiseMin(clip).eval(); };
  double cross = 0.0, first = 0.0, second = 0.0;
  for (const auto& [j, k] : pairs) {
    cross += c(j).dot(c(k));
    first += c(j).squaredNorm();
    second += c(k).squaredNorm();
  }
  stats.lag1_correlation = cross / std::sqrt(first * second);
  stats.threshold = std::max(settings.min_correlation,
                             settings.significance / std::sqrt(static_cast<double>(pairs.size())));
  return stats;
}

namespace {

// The solver of the evidence search's solves: `final`'s with the function tolerance (relative
// cost change) raised to `tolerance`, never tighter than `final`'s own. The parameter and
// gradient tolerances stay: relative to the norm of every state (positions of kilometres) a
// loose parameter tolerance would stop a solve metres short.
SolverSettings SearchSolver(SolverSettings final, double tolerance) {
  final.function_tolerance = std::max(final.function_tolerance, tolerance);
  return final;
}

// The correlation time of the GPS error by its evidence: along sigma_b = sqrt(q tau) (q the
// diffusion of the structure fit), the joint solve with error states at each tau gives the log
// evidence L(tau) (JointSmootherResult::log_evidence), maximised on the grid of factors of 2
// from start_tau_s (MaximiseLogEvidence). Each solve warm-starts from the last and stops at the
// search tolerance (SearchSolver); `joint` is left at the last one (the final solve's warm start:
// from the best grid point's solve instead, the final solve of the 1-hour drive stopped after one
// step at a higher cost, 13838.99 against 13838.48). Linearised (search_linearised): only
// start_tau_s is solved, and every other tau's L is that of the Gauss-Newton model about that
// solution (the problem built there, not solved: JointSmootherResult::log_evidence with solve
// off); tau changes only the error states' process weights, on which the problem is linear, so L
// comes out as a converged solve's (within 0.1 units on the simulated city drive). `joint` is
// then left at that one solve. The grid's (tau, L) in `evidence`.
double EvidenceTau(const GpsErrorModelSettings& s, double diffusion_m2_per_s,
                   const JointSmootherInput& input, JointSmootherOptions* options,
                   JointSmootherResult* joint, std::vector<TauEvidence>* evidence) {
  std::vector<EvidencePoint> tried;
  const auto at = [&](double tau) {
    options->gps.bias_tau_s = tau;
    options->gps.bias_sigma_m = std::sqrt(diffusion_m2_per_s * tau);
    if (s.search_linearised && !tried.empty()) {
      JointSmootherOptions at_first = *options;
      at_first.solve.run = false;
      return SmoothDrive(input, at_first, *joint).log_evidence;
    }
    *joint = SmoothDrive(input, *options, *joint);
    return joint->log_evidence;
  };
  const double tau =
      MaximiseLogEvidence({s.start_tau_s, 2.0, s.min_tau_s, s.max_tau_s}, at, &tried);
  for (const EvidencePoint& point : tried)
    evidence->push_back({point.parameter, point.log_evidence});
  return tau;
}

}  // namespace

GpsErrorModelEstimate ApplyGpsErrorModel(const GpsErrorModelSettings& s,
                                         const JointSmootherInput& input,
                                         JointSmootherOptions* options,
                                         JointSmootherResult* joint) {
  CheckGpsErrorModelSettings(s);
  GpsErrorModelEstimate e;
  e.requested = s.model == GpsErrorModel::kAuto          ? "auto"
                : s.model == GpsErrorModel::kGaussMarkov ? "gauss-markov"
                                                         : "white";
  e.white_sigma_m = options->gps.sigma_m;
  if (s.model != GpsErrorModel::kAuto) {
    if (options->gps.bias_sigma_m > 0.0) {
      e.chosen = "gauss-markov";
      e.bias_sigma_m = options->gps.bias_sigma_m;
      e.bias_tau_s = options->gps.bias_tau_s;
    }
    return e;
  }
  e.residuals = AnalyseGpsResiduals(*joint, input.gps, *options, s);
  const GpsResidualStatistics& stats = e.residuals;
  if (stats.white_sigma_m >= s.min_white_sigma_m) e.white_sigma_m = stats.white_sigma_m;
  if (!stats.Correlated()) return e;
  // Correlated: tau by the evidence along sigma_b = sqrt(q tau), then the final solve there
  // with the white sigma of the fit (and the covariances, if asked).
  const JointSmootherOptions final_options = *options;
  options->gps.sigma_m = e.white_sigma_m;
  options->covariance.compute = false;
  options->solve.compute_log_evidence = true;
  options->solve.settings = SearchSolver(options->solve.settings, s.search_tolerance);
  const double tau = EvidenceTau(s, stats.diffusion_m2_per_s, input, options, joint, &e.evidence);
  options->gps.bias_tau_s = tau;
  options->gps.bias_sigma_m = std::sqrt(stats.diffusion_m2_per_s * tau);
  options->covariance.compute = final_options.covariance.compute;
  options->solve.compute_log_evidence = final_options.solve.compute_log_evidence;
  options->solve.settings = final_options.solve.settings;
  *joint = SmoothDrive(input, *options, *joint);
  // The search's solves (all its points, or only the first when linearised) and the final one.
  e.passes = (s.search_linearised ? 1 : static_cast<int>(e.evidence.size())) + 1;
  e.chosen = "gauss-markov";
  e.bias_sigma_m = options->gps.bias_sigma_m;
  e.bias_tau_s = options->gps.bias_tau_s;
  return e;
}

std::string GpsErrorModelEstimate::Describe() const {
  std::string line = "GPS error model " + chosen + " (" + requested + "): white sigma " +
                     Fixed(white_sigma_m, 2) + " m at HDOP 1";
  if (chosen == "gauss-markov") {
    line += ", bias sigma " + Fixed(bias_sigma_m, 2) + " m, correlation time " +
            Fixed(bias_tau_s, 0) + " s";
  }
  if (std::isfinite(residuals.lag1_correlation)) {
    line += "; white solve's residuals: lag-one correlation " +
            Fixed(residuals.lag1_correlation, 2) + " (threshold " + Fixed(residuals.threshold, 2) +
            "), scale " + Fixed(residuals.residual_sigma_m, 2) + " m, diffusion " +
            Fixed(residuals.diffusion_m2_per_s * 1e3, 1) + " mm^2/s";
  }
  if (!evidence.empty()) {
    // Each correlation time tried with its log evidence against the best one's (0).
    std::vector<TauEvidence> tried = evidence;
    std::sort(tried.begin(), tried.end(),
              [](const TauEvidence& a, const TauEvidence& b) { return a.tau_s < b.tau_s; });
    double best = -std::numeric_limits<double>::infinity();
    for (const TauEvidence& t : tried) best = std::max(best, t.log_evidence);
    std::vector<std::string> items;
    for (const TauEvidence& t : tried) {
      items.push_back(Fixed(t.tau_s, 0) + " s " + Fixed(t.log_evidence - best, 1));
    }
    line += "; log evidence by correlation time: " + Join(items);
  }
  if (passes > 0) line += "; " + std::to_string(passes) + " solve(s) with error states";
  return line;
}

std::string GpsErrorModelEstimate::Brief() const {
  if (chosen != "gauss-markov") return chosen;
  return chosen + " (bias " + Fixed(bias_sigma_m, 2) + " m, " + Fixed(bias_tau_s, 0) + " s)";
}

}  // namespace nav::solvers
