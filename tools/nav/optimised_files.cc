#include "optimised_files.h"

#include <cmath>

#include "nav/output/table_writer.h"

namespace nav::cli {

namespace {

double Wrap(double angle_rad) { return std::remainder(angle_rad, 2.0 * M_PI); }

// sigma of a 95 % interval's half width (value -+ 1.96 sigma).
double SigmaOfInterval(double low, double high) {
  return std::isfinite(low) && std::isfinite(high) ? (high - low) / (2.0 * 1.96) : kNaN;
}

}  // namespace

void WriteMagCalibrationCsv(const std::string& dir, const pipeline::OptimiseResult& r,
                            std::string_view source) {
  const solvers::MagCalibrationResult<2>& fit = r.mag;
  const solvers::MagCalibration2d& c = fit.calibration;
  const bool fitted = source != "file";
  // The fit's sigma of a named free coordinate (NaN when held or without a covariance).
  auto sigma = [&](const std::string& name) {
    if (!fitted || !fit.covariance) return kNaN;
    for (std::size_t i = 0; i < fit.parameter_names.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      if (fit.parameter_names[i] == name) return std::sqrt((*fit.covariance)(k, k));
    }
    return kNaN;
  };
  output::NameValueWriter out(dir, "mag_calibration.csv");
  out.AddText("source", source);
  out.AddText("fit_type", fitted ? solvers::MagFitTypeName(fit.fit_type) : "file");
  out.AddWithSigma("hard_iron_x", c.hard_iron_tesla.x(), "T", sigma("hard_iron_x"));
  out.AddWithSigma("hard_iron_y", c.hard_iron_tesla.y(), "T", sigma("hard_iron_y"));
  out.Add("soft_iron_w11", c.soft_iron(0, 0), "-");
  out.Add("soft_iron_w12", c.soft_iron(0, 1), "-");
  out.Add("soft_iron_w22", c.soft_iron(1, 1), "-");
  out.AddWithSigma("field_horizontal", c.field_tesla, "T", sigma("field"));
  if (fitted) {
    out.Add("samples", static_cast<double>(fit.samples), "-");
    out.Add("outliers", static_cast<double>(fit.outliers), "-");
    out.Add("rms_distance", fit.rms_distance_tesla, "T");
    out.Add("noise_sigma", fit.noise_sigma_tesla, "T");
    out.Add("variance_factor", fit.variance_factor, "-");
  }
  out.Close();
}

void WriteLeverArmCsv(const std::string& dir, const pipeline::OptimiseResult& r) {
  output::NameValueWriter out(dir, "lever_arm.csv");
  if (r.lever) {
    const solvers::LeverArmResult& l = *r.lever;
    out.Add("x_c", l.x_c_m, "m", SigmaOfInterval(l.x_c_ci95_low_m, l.x_c_ci95_high_m),
            l.x_c_ci95_low_m, l.x_c_ci95_high_m);
    out.AddWithSigma("lateral_accel_bias", l.b_y_mps2, "m/s^2",
                     l.covariance ? std::sqrt((*l.covariance)(1, 1)) : kNaN);
    out.AddWithSigma("kappa", l.kappa, "-", l.kappa_sigma);
    out.Add("samples", static_cast<double>(l.samples_used), "-");
    out.Add("x_c_sigma_inflation", l.x_c_sigma_inflation, "-");
    out.Add("noise_sigma", l.noise_sigma_mps2, "m/s^2");
    out.Add("x_c_mean_of_ratio", r.lever_mean_of_ratio_m, "m");
  }
  out.Close();
}

void WriteJointGlobalsCsv(const std::string& dir, const solvers::JointSmootherResult& joint) {
  output::NameValueWriter out(dir, "joint_globals.csv");
  for (const solvers::JointGlobalEstimate& g : joint.globals) {
    if (g.estimated) {
      out.Add(g.name, g.value, g.unit, g.sigma, g.ci95_low, g.ci95_high);
    } else {
      out.Add(g.name, g.value, g.unit, 0.0, g.value, g.value);
    }
  }
  out.Close();
}

void WriteYawSmootherCsv(const std::string& dir, const solvers::YawSmootherResult& yaw) {
  output::CsvWriter out(dir, "yaw_smoother.csv");
  for (std::size_t i = 0; i < yaw.keyframe_time_s.size(); ++i) {
    out.Number(yaw.keyframe_time_s[i]).Number(Wrap(yaw.yaw_enu_rad[i]));
    out.Number(yaw.gyro_bias_radps[i]).EndRow();
  }
  out.Close();
}

void WriteSpeedCsv(const std::string& dir, const solvers::AccelBiasResult& speed) {
  output::CsvWriter out(dir, "speed.csv");
  for (std::size_t i = 0; i < speed.keyframe_time_s.size(); ++i) {
    const double t = speed.keyframe_time_s[i];
    out.Number(t).Number(speed.speed_mps[i]).Number(speed.BiasAt(t));
    if (i < speed.road_gravity_mps2.size()) {
      out.Number(speed.road_gravity_mps2[i]);
    } else {
      out.Empty();
    }
    out.EndRow();
  }
  out.Close();
}

void WriteTrajectoryCsv(const std::string& dir, const solvers::JointSmootherResult& joint) {
  output::CsvWriter out(dir, "trajectory.csv");
  for (std::size_t i = 0; i < joint.keyframe_time_s.size(); ++i) {
    const Eigen::Vector2d& p = joint.position_enu_m[i];
    out.Number(joint.keyframe_time_s[i]).Number(p.x()).Number(p.y());
    out.Number(Wrap(joint.yaw_enu_rad[i])).Number(joint.speed_mps[i]);
    out.Number(joint.gyro_bias_radps[i]).Number(joint.accel_bias_mps2[i]).EndRow();
  }
  out.Close();
}

void WritePositionCovarianceCsv(const std::string& dir, const solvers::JointSmootherResult& joint) {
  output::CsvWriter out(dir, "position_covariance.csv");
  for (std::size_t j = 0; j < joint.position_covariance_m2.size(); ++j) {
    const std::size_t k = joint.covariance_keyframes[j];
    const Eigen::Matrix2d& c = joint.position_covariance_m2[j];
    out.Number(joint.keyframe_time_s[k]).Number(joint.position_enu_m[k].x());
    out.Number(joint.position_enu_m[k].y()).Number(c(0, 0)).Number(c(0, 1)).Number(c(1, 1));
    out.EndRow();
  }
  out.Close();
}

void WriteGpsErrorCsv(const std::string& dir, const solvers::JointSmootherResult& joint) {
  output::CsvWriter out(dir, "gps_error.csv");
  for (std::size_t j = 0; j < joint.gps_bias_enu_m.size(); ++j) {
    out.Number(joint.gps_bias_stamp_s[j]).Number(joint.gps_bias_enu_m[j].x());
    out.Number(joint.gps_bias_enu_m[j].y()).EndRow();
  }
  out.Close();
}

std::vector<std::string> WriteOptimisedFiles(const std::string& dir,
                                             const pipeline::OptimiseResult& r,
                                             std::string_view mag_source) {
  std::vector<std::string> names = {
      "mag_calibration.csv", "lever_arm.csv",  "joint_globals.csv", "yaw_smoother.csv",
      "speed.csv",           "trajectory.csv", "trajectory.tum",    "position_covariance.csv"};
  WriteMagCalibrationCsv(dir, r, mag_source);
  WriteLeverArmCsv(dir, r);
  WriteJointGlobalsCsv(dir, r.joint);
  WriteYawSmootherCsv(dir, r.yaw);
  WriteSpeedCsv(dir, r.speed);
  WriteTrajectoryCsv(dir, r.joint);
  std::vector<double> east(r.joint.position_enu_m.size()), north(east.size());
  for (std::size_t i = 0; i < east.size(); ++i) {
    east[i] = r.joint.position_enu_m[i].x();
    north[i] = r.joint.position_enu_m[i].y();
  }
  output::WriteTum(dir, "trajectory.tum", r.t0_ns, r.joint.keyframe_time_s, east, north,
                   r.joint.yaw_enu_rad);
  WritePositionCovarianceCsv(dir, r.joint);
  if (!r.joint.gps_bias_enu_m.empty()) {
    WriteGpsErrorCsv(dir, r.joint);
    names.push_back("gps_error.csv");
  }
  return names;
}

void WriteComparisonCsv(const std::string& dir, const std::vector<ComparisonLine>& rows) {
  output::CsvWriter out(dir, "comparison.csv");
  for (const ComparisonLine& r : rows) {
    out.Text(r.group).Text(r.metric).Text(r.unit).Number(r.closed_form).Number(r.optimised);
    out.Number(r.onboard).Text(r.best).Text(r.closed_form_estimate).Text(r.optimised_estimate);
    out.EndRow();
  }
  out.Close();
}

}  // namespace nav::cli
