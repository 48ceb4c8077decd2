// CHOLMOD's supernodal switch (solver_settings.h): nav's cholmod_analyze, which Ceres' sparse
// Cholesky calls, lowers it for large matrices only.

#include <gtest/gtest.h>

#include "nav/solvers/solver_settings.h"

#if defined(__linux__)
#include <suitesparse/cholmod.h>
#endif

namespace nav::solvers {
namespace {

TEST(CholmodSupernodalSwitch, LowerOnlyForLargeMatrices) {
  EXPECT_EQ(CholmodSupernodalSwitch(0.0), 40.0);  // CHOLMOD's default
  EXPECT_EQ(CholmodSupernodalSwitch(kCholmodLargeMatrixNonzeros - 1.0), 40.0);
  EXPECT_EQ(CholmodSupernodalSwitch(kCholmodLargeMatrixNonzeros), 10.0);
}

#if defined(__linux__)
// The analysis of a symmetric band matrix (upper triangle stored, bandwidth 20: about 21 flops
// per entry of L, like the joint smoother's J^T J): simplicial below the size, supernodal from it.
bool AnalysedSupernodal(int n, double* switch_used) {
  constexpr int kBand = 20;
  cholmod_common common;
  cholmod_start(&common);
  const std::size_t nonzeros = static_cast<std::size_t>(n) * (kBand + 1);
  cholmod_sparse* a = cholmod_allocate_sparse(n, n, nonzeros, 1, 1, 1, CHOLMOD_PATTERN, &common);
  auto* p = static_cast<int*>(a->p);
  auto* rows = static_cast<int*>(a->i);
  int k = 0;
  for (int j = 0; j < n; ++j) {
    p[j] = k;
    for (int i = (j > kBand ? j - kBand : 0); i <= j; ++i) rows[k++] = i;
  }
  p[n] = k;
  common.nmethods = 1;
  common.method[0].ordering = CHOLMOD_NATURAL;
  common.postorder = 0;
  cholmod_factor* factor = cholmod_analyze(a, &common);
  const bool supernodal = factor != nullptr && factor->is_super;
  *switch_used = common.supernodal_switch;
  cholmod_free_factor(&factor, &common);
  cholmod_free_sparse(&a, &common);
  cholmod_finish(&common);
  return supernodal;
}

TEST(CholmodSupernodalSwitch, AppliedByCholmodAnalyze) {
  double switch_used = 0.0;
  EXPECT_FALSE(AnalysedSupernodal(2000, &switch_used));  // 42 000 entries
  EXPECT_EQ(switch_used, 40.0);
  EXPECT_TRUE(AnalysedSupernodal(100000, &switch_used));  // 2.1 M entries
  EXPECT_EQ(switch_used, 10.0);
}
#endif

}  // namespace
}  // namespace nav::solvers
