// The magnetometer's weight in the chain of optimise_pipeline.h (step 5, after the first joint
// solve with GPS): the magnetic heading re-weighting (docs/solvers/mag-reweighting.md) and the
// learning of the magnetometer error model (docs/solvers/mag-error-model.md). Each re-solves the
// joint smoother warm-started and then the yaw smoother, and records what it did in the result
// (OptimiseResult::mag_reweight, mag_error, a warning).
#pragma once

#include "nav/pipeline/optimise_pipeline.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/yaw_smoother.h"

namespace nav::pipeline {

// Per-factor sigma of the magnetic heading, sigma_m = q_m / sqrt(dt_mag) [rad] (throws
// nav::Error on a bad density or interval).
double MagHeadingSigma(const solvers::JointSmootherOptions& options);

// Whitened RMS of the joint smoother's magnetic heading residuals: s / sigma_m with s its
// mag_heading_scatter_rad and sigma_m = q_m / sqrt(dt_mag) of the options it was solved with
// (about 1 where the density fits the magnetometer; NaN without magnetometer factors).
double MagHeadingWhitenedRms(const solvers::JointSmootherResult& joint,
                             const solvers::JointSmootherOptions& options);

// The magnetic heading re-weighting (OptimiseSettings::mag_reweight, mag_error_model reweight):
// when the joint smoother's whitened magnetic heading RMS is above mag_reweight_threshold, its
// sigma raised to the residuals' scatter (inflated for their correlation) and the joint smoother
// re-solved until that settles; the yaw smoother then re-solved with the scatter as its sigma.
void ReweightMagHeading(const OptimiseSettings& o, const solvers::YawSmootherInput& yaw_input,
                        OptimiseResult* r);

// The magnetometer error model (OptimiseSettings::mag_error_model auto): fitted to the joint
// smoother's GPS-aided magnetic heading residuals (to the magnetometer against the integrated
// gyro without GPS), and where needed both smoothers re-solved with it.
void LearnMagErrorModel(const OptimiseSettings& o, const solvers::YawSmootherInput& yaw_input,
                        OptimiseResult* r);

}  // namespace nav::pipeline
