#include "nav/solvers/gps_error_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/signal/signal.h"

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
  if (options.gps_mode == GpsMode::kNone || joint.keyframe_time_s.empty()) return out;
  for (const PlanarGpsFix& fix : gps) {
    const double t = fix.time_s - joint.gps_latency_s;
    const bool withheld =
        options.gps_mode == GpsMode::kOutages &&
        std::any_of(options.outages.begin(), options.outages.end(),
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

// Mean of b_j . b_k over the pairs of states (j, k) with s_k - s_j within 0.5 s of lag_s, and
// the mean of (|b_j|^2 + |b_k|^2) / 2 over the same pairs (both per axis); false without pairs.
bool LagMoments(const JointSmootherResult& joint, double lag_s, double* cross, double* power) {
  const auto& s = joint.gps_bias_stamp_s;
  const auto& b = joint.gps_bias_enu_m;
  double sum_cross = 0.0, sum_power = 0.0;
  std::size_t pairs = 0;
  for (std::size_t j = 0, k = 0; j < s.size(); ++j) {
    k = std::max(k, j);
    while (k < s.size() && s[k] - s[j] < lag_s - 0.5) ++k;
    if (k == s.size()) break;
    if (s[k] - s[j] > lag_s + 0.5) continue;
    sum_cross += b[j].dot(b[k]);
    sum_power += (b[j].squaredNorm() + b[k].squaredNorm()) / 2.0;
    ++pairs;
  }
  if (pairs == 0) return false;
  *cross = sum_cross / (2.0 * static_cast<double>(pairs));
  *power = sum_power / (2.0 * static_cast<double>(pairs));
  return true;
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
      !(s.significance > 0.0) || !(s.start_tau_s > 0.0) || !(s.min_white_sigma_m > 0.0) ||
      !positive(s.structure_lags_s) || !positive(s.correlation_lags_s)) {
    throw Error(
        "GPS error model auto: the pair gap, significance and start correlation time must be "
        "positive, the minimum white sigma positive, the minimum correlation in (0, 1), and the "
        "structure and correlation lags at "
        "least two positive values each (seconds)");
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

// The states m_j of a solve with generous error states hold the slow error b and a fast part
// (white noise and trajectory wiggle the states took), which decorrelates within seconds: beyond
// ~20 s their correlation is rho(L) = (1 - f) exp(-L / tau), f the fast part's share. The slope
// of ln rho(L) against L over correlation_lags_s (rho > 0.05) is -1 / tau whatever f is.
double BiasStatesCorrelationTime(const JointSmootherResult& joint,
                                 const std::vector<double>& lags_s) {
  std::vector<double> lags, log_rho;
  for (double lag : lags_s) {
    double cross = 0.0, power = 0.0;
    if (!LagMoments(joint, lag, &cross, &power) || !(cross > 0.05 * power)) continue;
    lags.push_back(lag);
    log_rho.push_back(std::log(cross / power));
  }
  double c = 0.0, slope = 0.0;
  if (!FitLine(lags, log_rho, &c, &slope) || !(slope < 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return -1.0 / slope;
}

GpsErrorModelEstimate ApplyGpsErrorModel(const GpsErrorModelSettings& s,
                                         const JointSmootherInput& input,
                                         JointSmootherOptions* options,
                                         JointSmootherResult* joint) {
  CheckGpsErrorModelSettings(s);
  GpsErrorModelEstimate e;
  e.requested = s.model == GpsErrorModel::kAuto          ? "auto"
                : s.model == GpsErrorModel::kGaussMarkov ? "gauss-markov"
                                                         : "white";
  e.white_sigma_m = options->gps_sigma_m;
  if (s.model != GpsErrorModel::kAuto) {
    if (options->gps_bias_sigma_m > 0.0) {
      e.chosen = "gauss-markov";
      e.bias_sigma_m = options->gps_bias_sigma_m;
      e.bias_tau_s = options->gps_bias_tau_s;
    }
    return e;
  }
  e.residuals = AnalyseGpsResiduals(*joint, input.gps, *options, s);
  const GpsResidualStatistics& stats = e.residuals;
  if (stats.white_sigma_m >= s.min_white_sigma_m) e.white_sigma_m = stats.white_sigma_m;
  if (!stats.Correlated()) return e;
  // Correlated: a first solve with generous states (long tau, sigma_b = sqrt(q tau)) for tau,
  // then the final one with sigma_b = sqrt(q tau) and the white sigma of the fit.
  const bool covariance = options->compute_covariance;
  options->gps_sigma_m = e.white_sigma_m;
  options->gps_bias_tau_s = s.start_tau_s;
  options->gps_bias_sigma_m = std::sqrt(stats.diffusion_m2_per_s * s.start_tau_s);
  options->compute_covariance = false;
  *joint = SmoothDrive(input, *options, *joint);
  // tau kept between half the shortest and ten times the longest lag fitted (beyond, the fit
  // extrapolates); not found (no decay over the lags): the generous values stay.
  const double tau = BiasStatesCorrelationTime(*joint, s.correlation_lags_s);
  if (std::isfinite(tau)) {
    const auto [shortest, longest] =
        std::minmax_element(s.correlation_lags_s.begin(), s.correlation_lags_s.end());
    options->gps_bias_tau_s = std::clamp(tau, *shortest / 2.0, *longest * 10.0);
    options->gps_bias_sigma_m = std::sqrt(stats.diffusion_m2_per_s * options->gps_bias_tau_s);
  }
  options->compute_covariance = covariance;
  *joint = SmoothDrive(input, *options, *joint);
  e.passes = 2;
  e.chosen = "gauss-markov";
  e.bias_sigma_m = options->gps_bias_sigma_m;
  e.bias_tau_s = options->gps_bias_tau_s;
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
  if (passes > 0) line += "; " + std::to_string(passes) + " solve(s) with error states";
  return line;
}

std::string GpsErrorModelEstimate::Brief() const {
  if (chosen != "gauss-markov") return chosen;
  return chosen + " (bias " + Fixed(bias_sigma_m, 2) + " m, " + Fixed(bias_tau_s, 0) + " s)";
}

void WriteGpsErrorStates(const JointSmootherResult& joint, std::ostream& out) {
  out << "t_s,bias_east_m,bias_north_m\n";
  for (std::size_t j = 0; j < joint.gps_bias_enu_m.size(); ++j) {
    char row[96];
    std::snprintf(row, sizeof(row), "%.3f,%.4f,%.4f\n", joint.gps_bias_stamp_s[j],
                  joint.gps_bias_enu_m[j].x(), joint.gps_bias_enu_m[j].y());
    out << row;
  }
}

}  // namespace nav::solvers
