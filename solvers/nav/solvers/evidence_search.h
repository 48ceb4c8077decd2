// The maximum of a model parameter's log evidence along a geometric grid: the search shared by
// the GPS error model's correlation time (gps_error_model.h) and the gyro bias walk
// (gyro_bias_walk.h), both on the joint smoother's Laplace evidence
// (JointSmootherResult::log_evidence).
#pragma once

#include <functional>
#include <limits>
#include <vector>

namespace nav::solvers {

// One parameter value tried and its log evidence (NaN: not computable, e.g. J^T J singular).
struct EvidencePoint {
  double parameter = 0.0;
  double log_evidence = std::numeric_limits<double>::quiet_NaN();
};

// The grid: from `start`, the parameter is multiplied (or divided) by `step` > 1 within
// [min, max].
struct EvidenceGrid {
  double start = 1.0;
  double step = 2.0;
  double min = 0.0;
  double max = std::numeric_limits<double>::infinity();
  // The walk goes on only while L grows by more than this [nats] per step (0: while it grows).
  double min_gain = 0.0;
};

// The parameter maximising L = log_evidence(x): L at start and at start * step; then the grid
// goes on in the direction where L grew while it grows, so the best point ends between two
// lower ones, and a parabola through the three in ln x puts the maximum. At a bound of the grid,
// with a non-finite L, or without curvature: the best grid point. Every point tried is appended
// to `tried` in the order evaluated.
double MaximiseLogEvidence(const EvidenceGrid& grid,
                           const std::function<double(double)>& log_evidence,
                           std::vector<EvidencePoint>* tried);

// The largest parameter whose log evidence is within `nats` of the best of `tried`, on the
// piecewise-linear interpolation of L in ln x between the points tried (the last point above the
// level if none is below it on the large side). Among values the data cannot tell apart, the
// loosest: its covariance is not overconfident where the evidence is flat.
double LoosestWithin(const std::vector<EvidencePoint>& tried, double nats);

}  // namespace nav::solvers
