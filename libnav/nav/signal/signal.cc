#include "nav/signal/signal.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "nav/core/drive.h"
#include "nav/core/units.h"

namespace nav::signal {

void UnwrapInPlace(std::vector<double>& angles_rad) {
  Unwrapper unwrapper;
  for (double& angle : angles_rad) angle = unwrapper.Next(angle);
}

std::vector<double> Unwrap(const std::vector<double>& angles_rad) {
  std::vector<double> out = angles_rad;
  UnwrapInPlace(out);
  return out;
}

void CumulativeTrapezoid(const std::vector<double>& t_s, const std::vector<double>& y,
                         double initial, std::vector<double>* out_ptr) {
  std::vector<double>& out = *out_ptr;
  out.resize(y.size());
  if (y.empty()) return;
  double sum = initial;
  out[0] = sum;
  for (std::size_t k = 1; k < y.size(); ++k) {
    const double increment = TrapezoidIncrement(y[k - 1], y[k], t_s[k] - t_s[k - 1]);
    if (std::isfinite(increment)) sum += increment;
    out[k] = sum;
  }
}

std::vector<double> CumulativeTrapezoid(const std::vector<double>& t_s,
                                        const std::vector<double>& y, double initial) {
  std::vector<double> out;
  CumulativeTrapezoid(t_s, y, initial, &out);
  return out;
}

void Gradient(const std::vector<double>& t_s, const std::vector<double>& y,
              std::vector<double>* out_ptr) {
  std::vector<double>& out = *out_ptr;
  const std::size_t n = y.size();
  if (n < 2) {
    out.assign(n, kNaN);
    return;
  }
  out.resize(n);
  for (std::size_t k = 0; k < n; ++k) out[k] = GradientAt(t_s.data(), y.data(), n, k);
}

std::vector<double> Gradient(const std::vector<double>& t_s, const std::vector<double>& y) {
  std::vector<double> out;
  Gradient(t_s, y, &out);
  return out;
}

namespace {
double Lerp(double t0, double y0, double t1, double y1, double t) {
  if (t1 <= t0) return y0;
  return y0 + (y1 - y0) * (t - t0) / (t1 - t0);
}
}  // namespace

void InterpolateAt(const std::vector<double>& t_src, const std::vector<double>& y_src,
                   const std::vector<double>& t_query, std::vector<double>* out_ptr) {
  std::vector<double>& out = *out_ptr;
  out.resize(t_query.size());
  if (t_src.empty()) {
    std::fill(out.begin(), out.end(), kNaN);
    return;
  }
  std::size_t j = 0;
  for (std::size_t i = 0; i < t_query.size(); ++i) {
    const double t = t_query[i];
    if (!(t >= t_src.front() && t <= t_src.back())) {
      out[i] = kNaN;
      continue;
    }
    if (i > 0 && t < t_query[i - 1]) j = 0;  // queries out of order: restart the walk
    while (j + 1 < t_src.size() && t_src[j + 1] < t) ++j;
    if (j + 1 >= t_src.size()) {
      out[i] = y_src[j];
      continue;
    }
    out[i] = Lerp(t_src[j], y_src[j], t_src[j + 1], y_src[j + 1], t);
  }
}

std::vector<double> InterpolateAt(const std::vector<double>& t_src,
                                  const std::vector<double>& y_src,
                                  const std::vector<double>& t_query) {
  std::vector<double> out;
  InterpolateAt(t_src, y_src, t_query, &out);
  return out;
}

double InterpolateOne(const std::vector<double>& t_src, const std::vector<double>& y_src,
                      double t_query) {
  if (t_src.empty() || !(t_query >= t_src.front() && t_query <= t_src.back())) return kNaN;
  auto it = std::lower_bound(t_src.begin(), t_src.end(), t_query);
  std::size_t j = static_cast<std::size_t>(it - t_src.begin());
  if (j == 0) return y_src[0];
  return Lerp(t_src[j - 1], y_src[j - 1], t_src[j], y_src[j], t_query);
}

std::vector<double> LowPassFirstOrder(const std::vector<double>& t_s, const std::vector<double>& x,
                                      double tau_s) {
  std::vector<double> out(x.size());
  if (x.empty()) return out;
  out[0] = x[0];
  for (std::size_t k = 1; k < x.size(); ++k) {
    const double dt = t_s[k] - t_s[k - 1];
    const double a = dt / (tau_s + dt);
    out[k] = out[k - 1] + a * (x[k] - out[k - 1]);
  }
  return out;
}

std::vector<double> HighPassFirstOrder(const std::vector<double>& t_s, const std::vector<double>& x,
                                       double tau_s) {
  std::vector<double> out(x.size());
  if (x.empty()) return out;
  out[0] = 0.0;
  for (std::size_t k = 1; k < x.size(); ++k) {
    const double dt = t_s[k] - t_s[k - 1];
    const double b = tau_s / (tau_s + dt);
    out[k] = b * (out[k - 1] + x[k] - x[k - 1]);
  }
  return out;
}

double TimeConstantFromCutoff(double cutoff_hz) { return 1.0 / (2.0 * kPi * cutoff_hz); }

RunningMoments::RunningMoments(const double* x, std::size_t n) : x_(x) {
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(x[i])) {
      centre_ = x[i];
      break;
    }
  }
}

void MovingStdDev(const std::vector<double>& x, std::size_t half_window,
                  std::vector<double>* out_ptr) {
  std::vector<double>& out = *out_ptr;
  const std::size_t n = x.size();
  out.resize(n);
  RunningMoments moments(x.data(), n);
  std::size_t lo = 0, hi = 0;
  for (std::size_t k = 0; k < n; ++k) {
    SlideCentredWindow(
        k, n, half_window, &lo, &hi, [&](std::size_t i) { moments.Add(i); },
        [&](std::size_t i) { moments.Remove(i); });
    out[k] = moments.StdDev();
  }
}

std::vector<double> MovingStdDev(const std::vector<double>& x, std::size_t half_window) {
  std::vector<double> out;
  MovingStdDev(x, half_window, &out);
  return out;
}

std::vector<double> MedianOf3(const std::vector<double>& x) {
  std::vector<double> out = x;
  for (std::size_t k = 1; k + 1 < x.size(); ++k) {
    const double a = x[k - 1], b = x[k], c = x[k + 1];
    out[k] = std::max(std::min(a, b), std::min(std::max(a, b), c));
  }
  return out;
}

std::vector<Interval> RunsLongerThan(const std::vector<double>& t_s, const std::vector<bool>& flags,
                                     double min_duration_s) {
  std::vector<Interval> runs;
  std::size_t k = 0;
  const std::size_t n = flags.size();
  while (k < n) {
    if (!flags[k]) {
      ++k;
      continue;
    }
    std::size_t end = k;
    while (end < n && flags[end]) ++end;
    if (t_s[end - 1] - t_s[k] >= min_duration_s) runs.push_back({k, end});
    k = end;
  }
  return runs;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  std::size_t count = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++count;
  }
  return count ? sum / static_cast<double>(count) : kNaN;
}

double StdDev(const std::vector<double>& values) {
  const double mean = Mean(values);
  if (!std::isfinite(mean)) return kNaN;
  double sum2 = 0.0;
  std::size_t count = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum2 += (v - mean) * (v - mean);
    ++count;
  }
  return std::sqrt(sum2 / static_cast<double>(count));
}

double Rms(const std::vector<double>& values) {
  double sum2 = 0.0;
  std::size_t count = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum2 += v * v;
    ++count;
  }
  return count ? std::sqrt(sum2 / static_cast<double>(count)) : kNaN;
}

double Percentile(std::vector<double> values, double p) {
  values.erase(
      std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
      values.end());
  return PercentileOfFiniteInPlace(&values, p);
}

namespace {

// Ranks r and r + 1 of [first, first + n) by std::nth_element.
void SelectAdjacent(double* first, std::size_t n, std::size_t r, double* at_r, double* at_next) {
  std::nth_element(first, first + r, first + n);
  *at_r = first[r];
  *at_next = r + 1 < n ? *std::min_element(first + r + 1, first + n) : *at_r;
}

// The order statistics of ranks r and r + 1 (0-based: the (r+1)-th and (r+2)-th smallest) of
// non-empty values without NaN, reordering them: O(n). *at_next is the rank-r value when
// r + 1 == n. Large inputs are first narrowed to a bracket of ranks estimated from a fixed sample
// of the values (Floyd and Rivest's selection), so that std::nth_element runs on a few per cent of
// them; the results are exactly those of std::nth_element on all of them.
void AdjacentOrderStatistics(std::vector<double>* values_ptr, std::size_t r, double* at_r,
                             double* at_next) {
  std::vector<double>& v = *values_ptr;
  const std::size_t n = v.size();
  constexpr std::size_t kSample = 4096;
  if (n >= 8 * kSample) {
    // Sample every (n / kSample)-th value; the sample rank of the wanted quantile has a standard
    // deviation of at most sqrt(kSample) / 2 = 32, so +-160 sample ranks (5 sigma) bracket it.
    std::vector<double> sample(kSample);
    for (std::size_t i = 0; i < kSample; ++i) sample[i] = v[i * (n / kSample)];
    const double centre =
        static_cast<double>(r) / static_cast<double>(n - 1) * static_cast<double>(kSample - 1);
    constexpr double kMargin = 160.0;
    const double lo_rank = std::floor(centre - kMargin), hi_rank = std::ceil(centre + kMargin);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double lo = -kInf, hi = kInf;
    // The two sample order statistics by selection (the sample needs no full sort).
    if (lo_rank > 0.0) {
      const auto at = sample.begin() + static_cast<std::ptrdiff_t>(lo_rank);
      std::nth_element(sample.begin(), at, sample.end());
      lo = *at;
    }
    if (hi_rank < static_cast<double>(kSample - 1)) {
      const auto at = sample.begin() + static_cast<std::ptrdiff_t>(hi_rank);
      std::nth_element(sample.begin(), at, sample.end());
      hi = *at;
    }
    // One pass: count the values below the bracket, move those inside it to the front. The swap
    // is unconditional (branch-free): [0, inside) holds bracket values, [inside, i) the others.
    std::size_t below = 0, inside = 0;
    double* const data = v.data();
    for (std::size_t i = 0; i < n; ++i) {
      const double x = data[i];
      below += x < lo ? 1 : 0;
      const std::size_t in = (x >= lo && x <= hi) ? 1 : 0;
      data[i] = data[inside];
      data[inside] = x;
      inside += in;
    }
    if (below <= r && r + 1 < below + inside) {  // both ranks inside the bracket
      if (lo == hi) {
        // A collapsed bracket (heavy ties, as the intervals of a regular-rate series): every
        // value inside it equals lo, so both order statistics are lo without a selection.
        *at_r = *at_next = lo;
        return;
      }
      SelectAdjacent(v.data(), inside, r - below, at_r, at_next);
      return;
    }
  }
  SelectAdjacent(v.data(), n, r, at_r, at_next);  // small input, or the bracket missed
}

}  // namespace

double PercentileOfFiniteInPlace(std::vector<double>* values_ptr, double p) {
  std::vector<double>& values = *values_ptr;
  if (values.empty()) return kNaN;
  // Selection instead of a full sort: O(n).
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(rank));
  double low = 0.0, high = 0.0;
  AdjacentOrderStatistics(&values, below, &low, &high);
  if (below + 1 >= values.size()) return low;
  return low + (high - low) * (rank - static_cast<double>(below));
}

double Median(const std::vector<double>& values) { return Percentile(values, 50.0); }

double RobustSigmaAboutZero(const std::vector<double>& residuals) {
  std::vector<double> magnitude;
  magnitude.reserve(residuals.size());
  for (double r : residuals) {
    if (std::isfinite(r)) magnitude.push_back(std::abs(r));
  }
  return 1.4826 * PercentileOfFiniteInPlace(&magnitude, 50.0);
}

double RobustSigmaAboutMedian(const std::vector<double>& values) {
  const double centre = Median(values);
  std::vector<double> deviation;
  deviation.reserve(values.size());
  for (double v : values) {
    if (std::isfinite(v)) deviation.push_back(v - centre);
  }
  return RobustSigmaAboutZero(deviation);
}

std::size_t CountFinite(const std::vector<double>& values) {
  return static_cast<std::size_t>(
      std::count_if(values.begin(), values.end(), [](double v) { return std::isfinite(v); }));
}

double MedianInterval(const std::vector<double>& t_s) {
  if (t_s.size() < 2) return 0.0;
  std::vector<double> dt(t_s.size() - 1);
  for (std::size_t k = 1; k < t_s.size(); ++k) dt[k - 1] = t_s[k] - t_s[k - 1];
  return MedianOfIntervalsInPlace(&dt);
}

double MedianOfIntervalsInPlace(std::vector<double>* intervals) {
  std::vector<double>& dt = *intervals;
  if (dt.empty()) return 0.0;
  // Median by selection (times are finite: no NaN filtering needed); even count: mean of the two
  // middle values, as numpy.median.
  const std::size_t mid = dt.size() / 2;
  if (dt.size() % 2 == 1) {
    double median = 0.0, next = 0.0;
    AdjacentOrderStatistics(&dt, mid, &median, &next);
    return median;
  }
  double below = 0.0, above = 0.0;
  AdjacentOrderStatistics(&dt, mid - 1, &below, &above);
  return 0.5 * (below + above);
}

}  // namespace nav::signal
