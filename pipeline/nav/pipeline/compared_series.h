// What the comparison table (comparison.h), the GPS-outage estimator (outage_estimator.h) and the
// held-out evaluation (holdout.h) read from an optimise run in the same way: a function sampled
// at times, the run's GPS fixes as series, the joint smoother as the GPS would read it, and the
// simulator's truth in the frames of both estimators.
#pragma once

#include <functional>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/metrics.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/simulator.h"

namespace nav::pipeline {

// f(t) at each of t_s.
std::vector<double> SampledAt(const std::vector<double>& t_s,
                              const std::function<double(double)>& f);

// Fixes as series: time [s from the drive's first IMU sample], east and north [m].
struct GpsSeries {
  std::vector<double> t_s, east_m, north_m;
};
// The optimise run's GPS fixes (ENU about its first fix).
GpsSeries OptimisedGps(const OptimiseResult& o);

// The joint smoother's positions at t_s as the GPS would report them (its estimated GPS latency
// applied: solvers::JointSmootherResult::GpsReadingAt), in its ENU frame [m].
std::vector<metrics::Position2d> GpsReadingsAt(const solvers::JointSmootherResult& joint,
                                               const std::vector<double>& t_s);

// The truth in the closed-form's frame (UTM about its first fix) and in the optimised one's (ENU
// about its first fix); frames false (positions the simulator's own) when either lacks a GPS
// origin.
struct TruthFrames {
  metrics::Truth closed, optimised;
  bool frames = false;
};
TruthFrames TruthInBothFrames(const closed_form::ClosedFormResult& c, const OptimiseResult& o,
                              const sim::Truth& truth);

}  // namespace nav::pipeline
