// MaximiseLogEvidence (the geometric grid search and its parabola) and LoosestWithin on known
// curves.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nav/core/error.h"
#include "nav/solvers/evidence_search.h"

namespace nav::solvers {
namespace {

// A log evidence with its maximum at `peak`, quadratic in ln x (the parabola is then exact).
auto Peaked(double peak) {
  return [peak](double x) { return -std::pow(std::log(x / peak), 2); };
}

TEST(EvidenceSearch, FindsAPeakAboveAndBelowTheStartExactlyOnAQuadraticInLogX) {
  for (const double peak : {7.0, 0.013}) {
    std::vector<EvidencePoint> tried;
    const double found = MaximiseLogEvidence({1.0, 2.0, 1e-6, 1e6}, Peaked(peak), &tried);
    EXPECT_NEAR(found / peak, 1.0, 1e-9) << "peak " << peak;
    // the start and its first step, then on towards the peak until the evidence falls
    ASSERT_GE(tried.size(), 3U);
    EXPECT_EQ(tried[0].parameter, 1.0);
    EXPECT_EQ(tried[1].parameter, 2.0);
    EXPECT_LT(tried.back().log_evidence, -1e-3);
  }
}

TEST(EvidenceSearch, StopsAtTheGridsBoundAndOnANonFiniteEvidence) {
  std::vector<EvidencePoint> tried;
  // the peak beyond max: the last grid point inside the bound
  EXPECT_DOUBLE_EQ(MaximiseLogEvidence({1.0, 2.0, 0.5, 8.0}, Peaked(100.0), &tried), 8.0);
  EXPECT_EQ(tried.size(), 4U);  // 1, 2, 4, 8
  tried.clear();
  // a NaN at the start: the start is returned, nothing more tried
  const auto nan_at_start = [](double x) { return x == 1.0 ? std::nan("") : -x; };
  EXPECT_DOUBLE_EQ(MaximiseLogEvidence({1.0, 2.0, 0.1, 10.0}, nan_at_start, &tried), 1.0);
  EXPECT_EQ(tried.size(), 2U);
}

TEST(EvidenceSearch, StopsWhereAStepGainsLessThanTheMinimumGain) {
  // rising towards 0 as -x: gains 0.5, 0.25, 0.125, ... per halving from 1
  const auto rising = [](double x) { return -x; };
  std::vector<EvidencePoint> tried;
  EvidenceGrid grid{1.0, 2.0, 1e-6, 10.0};
  grid.min_gain = 0.2;
  MaximiseLogEvidence(grid, rising, &tried);
  // 1, 2 (lower), 0.5 (+0.5), 0.25 (+0.25), 0.125 (+0.125 < 0.2: stop)
  ASSERT_EQ(tried.size(), 5U);
  EXPECT_DOUBLE_EQ(tried.back().parameter, 0.125);
  tried.clear();
  grid.min_gain = 0.0;
  MaximiseLogEvidence(grid, rising, &tried);
  EXPECT_LT(tried.back().parameter, 2e-6);  // on to the grid's bound
}

TEST(EvidenceSearch, RejectsABadGrid) {
  std::vector<EvidencePoint> tried;
  EXPECT_THROW(MaximiseLogEvidence({1.0, 1.0, 0.1, 10.0}, Peaked(1.0), &tried), Error);
  EXPECT_THROW(MaximiseLogEvidence({20.0, 2.0, 0.1, 10.0}, Peaked(1.0), &tried), Error);
  EXPECT_TRUE(tried.empty());
}

TEST(EvidenceSearch, LoosestWithinInterpolatesWhereTheEvidenceFallsThroughTheLevel) {
  // flat below 1, then falling by 1 nat per factor of 10 (linear in ln x)
  std::vector<EvidencePoint> tried;
  for (const double x : {100.0, 1.0, 0.01, 10.0, 0.1}) {
    tried.push_back({x, x <= 1.0 ? 0.0 : -std::log10(x)});
  }
  EXPECT_NEAR(LoosestWithin(tried, 0.5), std::sqrt(10.0), 1e-12);
  EXPECT_NEAR(LoosestWithin(tried, 0.0), 1.0, 1e-12);
  // every point within the level: the largest
  EXPECT_DOUBLE_EQ(LoosestWithin(tried, 5.0), 100.0);
  // non-finite points are left out; none finite is an error
  tried.push_back({1000.0, std::nan("")});
  EXPECT_DOUBLE_EQ(LoosestWithin(tried, 5.0), 100.0);
  EXPECT_THROW(LoosestWithin({{1.0, std::nan("")}}, 0.5), Error);
}

}  // namespace
}  // namespace nav::solvers
