// Small signal-processing functions shared by the closed-form pipeline, the metrics and the
// solvers' initial guesses. Series are plain std::vector<double> sampled at (possibly irregular)
// times in seconds; every function makes one pass and allocates its output once.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace nav::signal {

// numpy.unwrap: adds multiples of 2*pi so that consecutive samples differ by at most pi.
// Non-finite samples are kept as they are and do not break the unwrapping of the rest.
std::vector<double> Unwrap(const std::vector<double>& angles_rad);
void UnwrapInPlace(std::vector<double>& angles_rad);

// The same, one sample at a time (for loops that compute the angles as they go).
class Unwrapper {
 public:
  double Next(double angle_rad) {
    if (!(angle_rad - angle_rad == 0.0)) return angle_rad;  // NaN/inf: passed through
    if (have_) {
      // Step wrapped to [-pi, pi), accumulated on the previous unwrapped value.
      double step = angle_rad - previous_raw_;
      while (step >= kPiValue) step -= 2.0 * kPiValue;
      while (step < -kPiValue) step += 2.0 * kPiValue;
      previous_out_ += step;
    } else {
      previous_out_ = angle_rad;
      have_ = true;
    }
    previous_raw_ = angle_rad;
    return previous_out_;
  }

 private:
  static constexpr double kPiValue = 3.14159265358979323846;
  bool have_ = false;
  double previous_raw_ = 0.0;
  double previous_out_ = 0.0;
};

// One trapezoid step: (y0 + y1) / 2 * dt (the increment of CumulativeTrapezoid, for loops that
// integrate as they go).
inline double TrapezoidIncrement(double y0, double y1, double dt) { return 0.5 * (y0 + y1) * dt; }

// Cumulative trapezoid integral: out[0] = initial, out[k] = out[k-1] + (y[k-1] + y[k])/2 *
// (t[k] - t[k-1]). A non-finite y contributes nothing to the intervals it bounds.
std::vector<double> CumulativeTrapezoid(const std::vector<double>& t_s,
                                        const std::vector<double>& y, double initial = 0.0);
// Into *out (resized; its capacity is reused), as every function's out-parameter form below.
void CumulativeTrapezoid(const std::vector<double>& t_s, const std::vector<double>& y,
                         double initial, std::vector<double>* out);

// Derivative by central differences (numpy.gradient with irregular spacing: one-sided at the ends).
// GradientAt is sample k of it (n >= 2), for loops that compute it as they go.
inline double GradientAt(const double* t_s, const double* y, std::size_t n, std::size_t k) {
  if (k == 0) return (y[1] - y[0]) / (t_s[1] - t_s[0]);
  if (k + 1 == n) return (y[n - 1] - y[n - 2]) / (t_s[n - 1] - t_s[n - 2]);
  // Second-order accurate for uneven spacing (as numpy.gradient).
  const double h1 = t_s[k] - t_s[k - 1];
  const double h2 = t_s[k + 1] - t_s[k];
  return (h1 * h1 * y[k + 1] - h2 * h2 * y[k - 1] + (h2 * h2 - h1 * h1) * y[k]) /
         (h1 * h2 * (h1 + h2));
}
std::vector<double> Gradient(const std::vector<double>& t_s, const std::vector<double>& y);
void Gradient(const std::vector<double>& t_s, const std::vector<double>& y,
              std::vector<double>* out);

// Linear interpolation of (t_src, y_src) at increasing query times; NaN outside [t_src.front(),
// t_src.back()] or where a bracketing sample is non-finite. t_src must be non-decreasing.
// Both sequences are walked once (O(n + m)).
std::vector<double> InterpolateAt(const std::vector<double>& t_src,
                                  const std::vector<double>& y_src,
                                  const std::vector<double>& t_query);
void InterpolateAt(const std::vector<double>& t_src, const std::vector<double>& y_src,
                   const std::vector<double>& t_query, std::vector<double>* out);
// One query (binary search), same rules.
double InterpolateOne(const std::vector<double>& t_src, const std::vector<double>& y_src,
                      double t_query);

// First-order low-pass with time constant tau [s], discretised per sample (irregular dt):
//   a = dt / (tau + dt),  out[k] = out[k-1] + a * (x[k] - out[k-1]),  out[0] = x[0].
std::vector<double> LowPassFirstOrder(const std::vector<double>& t_s, const std::vector<double>& x,
                                      double tau_s);
// First-order high-pass with time constant tau [s] (the complement of the low-pass above):
//   b = tau / (tau + dt),  out[k] = b * (out[k-1] + x[k] - x[k-1]),  out[0] = 0.
std::vector<double> HighPassFirstOrder(const std::vector<double>& t_s, const std::vector<double>& x,
                                       double tau_s);
// Time constant of a first-order filter with cutoff frequency fc [Hz]: tau = 1 / (2 pi fc).
double TimeConstantFromCutoff(double cutoff_hz);

// Running sums of x and x^2 over a sliding window of indices, for a moving standard deviation:
//   var = E[(x - c)^2] - E[x - c]^2,
// with the values centred on c = the series' first finite sample to keep the subtraction well
// conditioned. Non-finite samples are left out of the sums. Several series can slide in lockstep
// (one pass for several moving standard deviations).
class RunningMoments {
 public:
  RunningMoments(const double* x, std::size_t n);
  void Add(std::size_t i) { Update(i, +1); }
  void Remove(std::size_t i) { Update(i, -1); }
  // Over the samples in the window; NaN with fewer than two. (Inline: called once a sample in the
  // pipeline's hot loops.)
  double StdDev() const {
    if (count_ <= 1) return std::numeric_limits<double>::quiet_NaN();
    const double mean = sum_ / static_cast<double>(count_);
    return std::sqrt(std::max(0.0, sum2_ / static_cast<double>(count_) - mean * mean));
  }

 private:
  void Update(std::size_t i, int sign) {
    const double v = x_[i] - centre_;
    if (!std::isfinite(v)) return;
    sum_ += sign * v;
    sum2_ += sign * v * v;
    count_ = sign > 0 ? count_ + 1 : count_ - 1;
  }
  const double* x_;
  double centre_ = 0.0;
  double sum_ = 0.0, sum2_ = 0.0;
  std::size_t count_ = 0;
};

// The window of sample k of a centred moving window of `half_window` samples each side, clipped
// at the ends: [k - h, k + h] as [lo, hi). Slides forward k = 0, 1, ..., calling add(i) for the
// samples entering and remove(i) for those leaving (entering first).
template <typename Add, typename Remove>
void SlideCentredWindow(std::size_t k, std::size_t n, std::size_t half_window, std::size_t* lo,
                        std::size_t* hi, Add add, Remove remove) {
  const std::size_t want_hi = std::min(n, k + half_window + 1);
  while (*hi < want_hi) add((*hi)++);
  const std::size_t want_lo = k > half_window ? k - half_window : 0;
  while (*lo < want_lo) remove((*lo)++);
}

// Standard deviation of x over a centred window of `half_window` samples each side (clipped at the
// ends), by running sums (RunningMoments): O(n). NaN where the window has fewer than 2 finite
// samples.
std::vector<double> MovingStdDev(const std::vector<double>& x, std::size_t half_window);
void MovingStdDev(const std::vector<double>& x, std::size_t half_window, std::vector<double>* out);

// Median of each sample and its two neighbours (the ends keep their value): removes single
// spikes (a GPS outlier makes one) and keeps steps.
std::vector<double> MedianOf3(const std::vector<double>& x);

// Runs of consecutive true flags lasting at least min_duration_s (t[last] - t[first]).
struct Interval {
  std::size_t begin = 0;  // first index inside
  std::size_t end = 0;    // one past the last index inside
};
std::vector<Interval> RunsLongerThan(const std::vector<double>& t_s, const std::vector<bool>& flags,
                                     double min_duration_s);

// Summary statistics over the finite values only (NaN when there are none).
double Mean(const std::vector<double>& values);
double StdDev(const std::vector<double>& values);  // population (divides by n)
double Rms(const std::vector<double>& values);
// Linear-interpolated percentile (numpy default), p in [0, 100].
double Percentile(std::vector<double> values, double p);
double Median(const std::vector<double>& values);
// 1.4826 median |r| over the finite residuals (NaN when there are none): the sigma of zero-mean
// Gaussian residuals, robust to a minority of outliers.
double RobustSigmaAboutZero(const std::vector<double>& residuals);
// 1.4826 median |x - median x| over the finite values (NaN when there are none).
double RobustSigmaAboutMedian(const std::vector<double>& values);
// The same over values that are all finite, reordering them (no copy: for callers that gathered
// the finite values into a buffer of their own). NaN when empty.
double PercentileOfFiniteInPlace(std::vector<double>* values, double p);
std::size_t CountFinite(const std::vector<double>& values);

// Median interval of increasing times [s] (0 for fewer than two samples).
double MedianInterval(const std::vector<double>& t_s);
// The median of intervals dt[k] = t[k+1] - t[k] already computed into *intervals (reordered).
double MedianOfIntervalsInPlace(std::vector<double>* intervals);

}  // namespace nav::signal
