// Learning the magnetometer error model (mag_error_model.h) from a drive: from the magnetic
// heading residuals of a GPS-aided joint solve, or without GPS from the magnetometer against the
// integrated gyro (docs/solvers/mag-error-model.md).
#pragma once

#include <vector>

#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/mag_error_model.h"

namespace nav::solvers {

// FitMagErrorModel of joint.mag_heading_residual_rad at the keyframes where the solve had GPS
// (all of them in GpsMode::kAll, those outside options.outages in kOutages; none in kNone: the
// fit is then not ok).
MagErrorFit FitMagErrorFromJoint(const JointSmootherResult& joint,
                                 const JointSmootherOptions& options,
                                 const MagErrorFitSettings& settings);

// FitMagErrorModel (with the drift term) of MagAgainstGyro at every `stride`-th sample: the
// GPS-free estimate.
MagErrorFit FitMagErrorFromGyro(const std::vector<double>& time_s,
                                const std::vector<double>& gyro_z_radps,
                                const std::vector<double>& mag_yaw_enu_rad, int stride,
                                MagErrorFitSettings settings);

// Whether a fit calls for the model: a disturbance sigma_d above `min_ratio` times the white
// factors' sigma `factor_sigma_rad` (the magnetometer is not white at that sigma).
bool MagErrorModelNeeded(const MagErrorFit& fit, double factor_sigma_rad, double min_ratio);

}  // namespace nav::solvers
