// The files of the optimised estimates (nav optimise and nav run write them with these functions;
// their definitions: nav/output/output_files.cc, docs/formats/outputs.md). Each writes one file
// into `dir` (which must exist) and throws nav::Error naming it when it cannot be written.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "nav/pipeline/optimise_pipeline.h"

namespace nav::cli {

// mag_calibration.csv: the ellipse fit u = W (m - c), |u| = F with its sigma and 95 % interval
// where the fit has a covariance; `source` says where the calibration came from ("circles",
// "drive": fitted on the drive and refined in the joint smoother, "file": read, not fitted).
void WriteMagCalibrationCsv(const std::string& dir, const pipeline::OptimiseResult& r,
                            std::string_view source);
// lever_arm.csv: x_c and the lateral model's terms (only the header when not estimated).
void WriteLeverArmCsv(const std::string& dir, const pipeline::OptimiseResult& r);
// joint_globals.csv: the joint smoother's globals; held ones get sigma 0 and interval = value.
void WriteJointGlobalsCsv(const std::string& dir, const solvers::JointSmootherResult& joint);
// yaw_smoother.csv, speed.csv, trajectory.csv, position_covariance.csv, gps_error.csv (local ENU,
// yaw wrapped to [-pi, pi]); gps_error.csv only when the GPS error states are on.
void WriteYawSmootherCsv(const std::string& dir, const solvers::YawSmootherResult& yaw);
void WriteSpeedCsv(const std::string& dir, const solvers::AccelBiasResult& speed);
void WriteTrajectoryCsv(const std::string& dir, const solvers::JointSmootherResult& joint);
void WritePositionCovarianceCsv(const std::string& dir, const solvers::JointSmootherResult& joint);
void WriteGpsErrorCsv(const std::string& dir, const solvers::JointSmootherResult& joint);

// The files both commands write, from one optimise result; returns their names.
std::vector<std::string> WriteOptimisedFiles(const std::string& dir,
                                             const pipeline::OptimiseResult& r,
                                             std::string_view mag_source);

// One row of comparison.csv (nav compare and nav run): the estimates' names are empty where the
// row does not name them, onboard NaN where the VN-100 has no such estimate, best "" where no
// value wins.
struct ComparisonLine {
  std::string group, metric, unit;
  std::string closed_form_estimate;
  double closed_form = kNaN;
  std::string optimised_estimate;
  double optimised = kNaN;
  double onboard = kNaN;
  std::string best;
};
void WriteComparisonCsv(const std::string& dir, const std::vector<ComparisonLine>& rows);

}  // namespace nav::cli
