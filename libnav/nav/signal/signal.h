// Small signal-processing helpers shared by the closed-form pipeline, the metrics and the solvers'
// initial guesses. Series are plain std::vector<double> sampled at (possibly irregular) times in
// seconds; every function makes one pass and allocates its output once.
#pragma once

#include <cstddef>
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

// Cumulative trapezoid integral: out[0] = initial, out[k] = out[k-1] + (y[k-1] + y[k])/2 *
// (t[k] - t[k-1]). A non-finite y contributes nothing to the intervals it bounds.
std::vector<double> CumulativeTrapezoid(const std::vector<double>& t_s,
                                        const std::vector<double>& y, double initial = 0.0);
// Into *out (resized; its capacity is reused), as every helper's out-parameter form below.
void CumulativeTrapezoid(const std::vector<double>& t_s, const std::vector<double>& y,
                         double initial, std::vector<double>* out);

// Derivative by central differences (numpy.gradient with irregular spacing: one-sided at the ends).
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

// Standard deviation of x over a centred window of `half_window` samples each side (clipped at the
// ends), by running sums: O(n). Non-finite samples are left out of the sums.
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
std::size_t CountFinite(const std::vector<double>& values);

// Median interval of increasing times [s] (0 for fewer than two samples).
double MedianInterval(const std::vector<double>& t_s);

}  // namespace nav::signal
