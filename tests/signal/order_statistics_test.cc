// Percentile, Median and MedianInterval select order statistics through a sampled bracket on
// large inputs (Floyd and Rivest's selection, signal.cc); they must equal the sorted values'.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "nav/signal/signal.h"

namespace nav::signal {
namespace {

// numpy's linear-interpolated percentile from the sorted values.
double SortedPercentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const double rank = p / 100.0 * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(rank));
  if (below + 1 >= values.size()) return values[below];
  return values[below] + (values[below + 1] - values[below]) * (rank - static_cast<double>(below));
}

TEST(OrderStatistics, PercentilesOfSmallAndLargeInputs) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (std::size_t n : {1u, 2u, 7u, 1000u, 40000u, 144361u}) {
    std::vector<double> values(n);
    for (double& v : values) v = normal(rng);
    for (double p : {0.0, 0.1, 25.0, 50.0, 95.0, 99.9, 100.0}) {
      EXPECT_EQ(Percentile(values, p), SortedPercentile(values, p)) << n << " " << p;
    }
  }
}

TEST(OrderStatistics, HeavyTailsDuplicatesAndSortedInput) {
  std::mt19937_64 rng(4);
  std::cauchy_distribution<double> cauchy(0.0, 1.0);
  std::vector<double> heavy(100001);
  for (double& v : heavy) v = cauchy(rng);  // the lever arm's x_c values look like this
  heavy[7] = std::nan("");                  // left out
  std::vector<double> finite = heavy;
  finite.erase(finite.begin() + 7);
  EXPECT_EQ(Median(heavy), SortedPercentile(finite, 50.0));
  std::vector<double> steps(100000);  // a few distinct values and one outlier
  for (std::size_t i = 0; i < steps.size(); ++i) {
    steps[i] = 0.025 + 1e-6 * static_cast<double>(i % 3);
  }
  steps[500] = 60.0;
  for (double p : {33.0, 50.0, 66.7, 99.999}) {
    EXPECT_EQ(Percentile(steps, p), SortedPercentile(steps, p)) << p;
  }
  std::vector<double> sorted(70000);
  for (std::size_t i = 0; i < sorted.size(); ++i) sorted[i] = static_cast<double>(i);
  EXPECT_EQ(Percentile(sorted, 50.0), SortedPercentile(sorted, 50.0));
  std::reverse(sorted.begin(), sorted.end());
  EXPECT_EQ(Percentile(sorted, 12.5), SortedPercentile(sorted, 12.5));
}

TEST(OrderStatistics, MedianIntervalOfLongJitteredSeries) {
  for (std::size_t n : {50001u, 50002u}) {  // odd and even interval counts
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) {
      t[i] = 0.025 * static_cast<double>(i) + 1e-4 * std::sin(0.1 * static_cast<double>(i));
    }
    std::vector<double> dt(n - 1);
    for (std::size_t i = 1; i < n; ++i) dt[i - 1] = t[i] - t[i - 1];
    std::sort(dt.begin(), dt.end());
    const std::size_t mid = dt.size() / 2;
    const double expected = dt.size() % 2 == 1 ? dt[mid] : 0.5 * (dt[mid - 1] + dt[mid]);
    EXPECT_EQ(MedianInterval(t), expected) << n;
  }
}

TEST(OrderStatistics, HeavyTiesCollapseTheBracket) {
  // Intervals of a regular 40 Hz series from integer nanoseconds: a few distinct values a few
  // ulps apart, one of them holding most samples (the bracket collapses onto it: no selection).
  std::vector<double> t(144361);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = static_cast<double>(static_cast<std::int64_t>(i) * 25'000'000) * 1e-9;
  }
  std::vector<double> dt(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) dt[i - 1] = t[i] - t[i - 1];
  EXPECT_EQ(MedianInterval(t), SortedPercentile(dt, 50.0));
  for (double p : {1.0, 10.0, 50.0, 90.0, 99.0}) {
    EXPECT_EQ(Percentile(dt, p), SortedPercentile(dt, p)) << p;
  }
  // Two equal halves of two values: the two middle ranks fall in different tie groups.
  std::vector<double> halves(100000);
  for (std::size_t i = 0; i < halves.size(); ++i) halves[i] = i % 2 == 0 ? 1.0 : 2.0;
  EXPECT_EQ(Median(halves), 1.5);
  halves.push_back(2.0);  // odd count: the middle rank is the first 2.0
  EXPECT_EQ(Median(halves), 2.0);
  std::vector<double> constant(50000, 0.025);
  EXPECT_EQ(Percentile(constant, 37.0), 0.025);
}

}  // namespace
}  // namespace nav::signal
