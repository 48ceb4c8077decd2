// Compares a cost function's Jacobians with central finite differences of its own residuals.
#pragma once

#include <cmath>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

namespace nav::solvers::testing {

// `parameters` holds one vector per parameter block (sizes as the cost function declares).
// `steps` gives the finite-difference step per block (default 1e-6 max(1, |x|)): blocks in
// tesla need steps near 1e-11. Each Jacobian entry must match the numeric derivative within
// abs_tol + rel_tol * |value|.
inline void ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost,
                                        std::vector<std::vector<double>> parameters,
                                        std::vector<double> steps = {}, double rel_tol = 1e-5,
                                        double abs_tol = 1e-6) {
  const int residuals = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  ASSERT_EQ(sizes.size(), parameters.size());
  std::vector<double*> blocks;
  for (auto& block : parameters) blocks.push_back(block.data());
  std::vector<std::vector<double>> jacobians(sizes.size());
  std::vector<double*> jacobian_ptrs;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    jacobians[b].assign(static_cast<std::size_t>(residuals * sizes[b]), 0.0);
    jacobian_ptrs.push_back(jacobians[b].data());
  }
  std::vector<double> r0(residuals);
  ASSERT_TRUE(cost.Evaluate(blocks.data(), r0.data(), jacobian_ptrs.data()));
  std::vector<double> plus(residuals), minus(residuals);
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    for (int j = 0; j < sizes[b]; ++j) {
      const double x = parameters[b][j];
      const double h = b < steps.size() ? steps[b] : 1e-6 * std::max(1.0, std::abs(x));
      parameters[b][j] = x + h;
      ASSERT_TRUE(cost.Evaluate(blocks.data(), plus.data(), nullptr));
      parameters[b][j] = x - h;
      ASSERT_TRUE(cost.Evaluate(blocks.data(), minus.data(), nullptr));
      parameters[b][j] = x;
      for (int i = 0; i < residuals; ++i) {
        const double numeric = (plus[i] - minus[i]) / (2.0 * h);
        const double analytic = jacobians[b][i * sizes[b] + j];
        EXPECT_NEAR(analytic, numeric, abs_tol + rel_tol * std::abs(numeric))
            << "block " << b << " parameter " << j << " residual " << i;
      }
    }
  }
}

}  // namespace nav::solvers::testing
