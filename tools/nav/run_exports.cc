// The files `nav run` writes beside the closed-form ones (their definitions:
// nav/output/output_files.cc; docs/formats/outputs.md lists every column).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "nav/core/error.h"
#include "nav/geo/geodesy.h"
#include "nav/output/table_writer.h"
#include "nav/signal/signal.h"
#include "optimised_files.h"
#include "run_internal.h"

namespace nav::cli {

namespace fs = std::filesystem;

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

double Wrap(double a) { return std::remainder(a, 2.0 * M_PI); }

std::ofstream Open(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw FileError(path, "cannot open for writing");
  out << std::setprecision(10);
  return out;
}

// Files go into `dir` and its `optimised/` folder; every name written is recorded in `files`.
class Writer {
 public:
  Writer(run::RunData& data, const std::string& dir)
      : data_(data), dir_(dir), optimised_((fs::path(dir) / "optimised").string()) {
    output::MakeFolder(optimised_);
  }
  // The folder of `name` (top or optimised/), recording the file.
  const std::string& Top(const std::string& name) { return Record(dir_, "", name); }
  const std::string& Optimised(const std::string& name) {
    return Record(optimised_, "optimised/", name);
  }
  std::string Path(const std::string& name) { return (fs::path(Top(name)) / name).string(); }
  // A file of optimised/ written by another function.
  void Record(const std::string& name) { data_.files.push_back("optimised/" + name); }
  const std::string& optimised_dir() const { return optimised_; }

 private:
  const std::string& Record(const std::string& dir, const std::string& prefix,
                            const std::string& name) {
    data_.files.push_back(prefix + name);
    return dir;
  }
  run::RunData& data_;
  std::string dir_, optimised_;
};

// Unwraps the finite values in place of a series with NaN gaps (the gaps keep their place).
std::vector<double> UnwrapFinite(std::vector<double> yaw) {
  std::vector<double> finite;
  for (double v : yaw) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  signal::UnwrapInPlace(finite);
  for (std::size_t i = 0, k = 0; i < yaw.size(); ++i) {
    if (std::isfinite(yaw[i])) yaw[i] = finite[k++];
  }
  return yaw;
}

// The fit's geometric distance of a raw sample m: u = W (m - c), d = (|u| - F) |u| / |W u| [T].
double MagDistance(const solvers::MagCalibration2d& c, const Eigen::Vector2d& m) {
  const Eigen::Vector2d u = c.soft_iron * (m - c.hard_iron_tesla);
  const double wu = (c.soft_iron * u).norm();
  return wu > 0.0 ? (u.norm() - c.field_tesla) * u.norm() / wu : kNaN;
}

void WriteMagnetometer(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  const solvers::MagCalibration2d& c = o.result.mag.calibration;
  WriteMagCalibrationCsv(w.Optimised("mag_calibration.csv"), o.result,
                         !o.mag_fitted   ? "file"
                         : d.has_circles ? "circles"
                                         : "drive");
  if (!d.has_circles) return;
  // Per circles sample: raw, calibrated u = W (m - c), and the residual distance d [T] (the
  // fit's residual before whitening).
  const closed_form::ImuArrays& ci = d.closed_form.circles;
  output::CsvWriter s(w.Optimised("mag_fit.csv"), "mag_fit.csv");
  for (std::size_t i = 0; i < ci.size(); ++i) {
    const Eigen::Vector2d m(ci.mag_x_tesla[i], ci.mag_y_tesla[i]);
    if (!m.allFinite()) continue;
    const Eigen::Vector2d u = c.soft_iron * (m - c.hard_iron_tesla);
    s.Number(ci.t_s[i]).Number(m.x()).Number(m.y()).Number(u.x()).Number(u.y());
    s.Number(MagDistance(c, m)).EndRow();
  }
  s.Close();
}

// A joint-smoother series in the closed form's frame (trajectory_utm.csv, position_covariance_utm
// .csv) beside the ENU files of optimised_files.h.
void WriteUtmSeries(const run::Optimised& o, Writer& w) {
  const solvers::JointSmootherResult& j = o.result.joint;
  {
    output::CsvWriter s(w.Optimised("trajectory_utm.csv"), "trajectory_utm.csv");
    for (std::size_t i = 0; i < j.keyframe_time_s.size(); ++i) {
      s.Number(j.keyframe_time_s[i]).Number(o.joint_east_m[i]).Number(o.joint_north_m[i]);
      s.Number(o.joint_yaw_unwrapped_rad[i]).EndRow();
    }
    s.Close();
  }
  // The marginal position covariance at the keyframes it was computed for; only the header when
  // the smoother gave none.
  output::CsvWriter s(w.Optimised("position_covariance_utm.csv"), "position_covariance_utm.csv");
  for (std::size_t i = 0; i < o.joint_position_covariance_m2.size(); ++i) {
    const std::size_t k = j.covariance_keyframes[i];
    const Eigen::Matrix2d& c = o.joint_position_covariance_m2[i];
    s.Number(j.keyframe_time_s[k]).Number(o.joint_east_m[k]).Number(o.joint_north_m[k]);
    s.Number(c(0, 0)).Number(c(0, 1)).Number(c(1, 1)).EndRow();
  }
  s.Close();
}

void WriteDriveSeries(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  const pipeline::OptimiseResult& r = o.result;
  {
    const std::vector<double> yaw = UnwrapFinite(r.mag_yaw_enu_rad);
    output::WriteSeriesCsv(w.Optimised("mag_yaw.csv"), "mag_yaw.csv", {&r.t_s, &yaw});
  }
  // The files nav optimise writes, from the same functions (local ENU).
  const std::string mag_source = !o.mag_fitted ? "file" : d.has_circles ? "circles" : "drive";
  for (const std::string& name : WriteOptimisedFiles(w.optimised_dir(), r, mag_source)) {
    w.Record(name);
  }
  WriteUtmSeries(o, w);
  {
    output::CsvWriter s(w.Optimised("bias_segments.csv"), "bias_segments.csv");
    for (const solvers::BiasSegment& b : r.speed.biases) {
      s.Number(b.start_s).Number(b.end_s).Number(b.bias_mps2).Number(b.sigma_mps2);
      s.Integer(b.observable ? 1 : 0).EndRow();
    }
    s.Close();
  }
  {
    output::CsvWriter s(w.Optimised("gps_fixes.csv"), "gps_fixes.csv");
    for (std::size_t i = 0; i < r.gps.size(); ++i) {
      const solvers::PlanarGpsFix& f = r.gps[i];
      s.Number(f.time_s).Number(o.gps_east_m[i]).Number(o.gps_north_m[i]).Number(f.hdop);
      s.Number(r.GpsFixSigma(f)).EndRow();
    }
    s.Close();
  }
  output::WriteTum(w.Optimised("trajectory_utm.tum"), "trajectory_utm.tum", d.closed_form.t0_ns,
                   r.joint.keyframe_time_s, o.joint_east_m, o.joint_north_m, r.joint.yaw_enu_rad);
}

// Residuals at the solution per factor family, recomputed from the estimates (robust losses not
// applied), in the factor's unit and whitened by the sigma the problem weights it with
// (whitened = residual / sigma, dimensionless: ~N(0, 1) for a family whose sigma fits the data).
class Residuals {
 public:
  Residuals(const std::string& dir, std::vector<run::ResidualFamily>* families)
      : out_(dir, "residuals.csv"), families_(families) {}
  void Add(const std::string& family, double residual, const std::string& unit, double sigma) {
    if (!std::isfinite(residual) || !(sigma > 0.0)) return;
    const double whitened = residual / sigma;
    out_.Text(family).Number(residual).Text(unit).Number(sigma).Number(whitened).EndRow();
    auto it = std::find_if(families_->begin(), families_->end(),
                           [&](const run::ResidualFamily& f) { return f.name == family; });
    if (it == families_->end()) {
      families_->push_back({family, unit, 0, 0.0});
      it = families_->end() - 1;
    }
    ++it->count;
    it->rms_whitened += whitened * whitened;  // sum of squares until Finish
  }
  void Finish() {
    out_.Close();
    for (run::ResidualFamily& f : *families_) {
      f.rms_whitened = f.count > 0 ? std::sqrt(f.rms_whitened / f.count) : kNaN;
    }
  }

 private:
  output::CsvWriter out_;
  std::vector<run::ResidualFamily>* families_;
};

void WriteResiduals(run::RunData& d, Writer& w) {
  const pipeline::OptimiseResult& r = d.optimised.result;
  d.residual_families.clear();
  Residuals out(w.Optimised("residuals.csv"), &d.residual_families);
  // 1. Magnetometer fit: d / sigma, sigma the fit's per-sample noise (datasheet or data-derived).
  if (d.optimised.mag_fitted) {
    for (const Eigen::Vector2d& m : r.circle_xy_tesla) {
      out.Add("magnetometer_distance", MagDistance(r.mag.calibration, m) * 1e6, "uT",
              r.mag.noise_sigma_tesla * 1e6);
    }
  }
  // 2. Yaw smoother's magnetic heading at its keyframes: wrap(psi_k - (psi_mag_k + offset)) /
  // sigma_m, sigma_m = q_m / sqrt(dt) (the density the pipeline solved with: re-weighted when the
  // magnetometer did not fit, OptimiseSettings::mag_reweight).
  const double heading_sigma_deg =
      solvers::SampleSigma(r.yaw_options.mag_heading_noise_density_rad_per_sqrt_hz, r.imu_dt_s,
                           "magnetic heading noise density") *
      kDegPerRad;
  const double offset = -d.options->optimise.declination_deg / kDegPerRad;
  for (std::size_t i = 0; i < r.yaw.keyframe_time_s.size(); ++i) {
    const auto k = std::lower_bound(r.t_s.begin(), r.t_s.end(), r.yaw.keyframe_time_s[i]);
    if (k == r.t_s.end()) continue;
    const double mag = r.mag_yaw_enu_rad[static_cast<std::size_t>(k - r.t_s.begin())];
    out.Add("magnetic_heading", Wrap(r.yaw.yaw_enu_rad[i] - mag - offset) * kDegPerRad, "deg",
            heading_sigma_deg);
  }
  // 5. Joint smoother's GPS position, per axis: (p(t_fix - latency) + b - z) / (sigma_gps HDOP),
  // the latency its estimated GPS time offset, b the fix's GPS error state (0 without them).
  for (const solvers::PlanarGpsFix& f : r.gps) {
    const Eigen::Vector2d e = r.joint.GpsFixResidual(f);
    out.Add("gps_position_east", e.x(), "m", r.GpsFixSigma(f));
    out.Add("gps_position_north", e.y(), "m", r.GpsFixSigma(f));
  }
  // 3. Speed problem's GPS speed: (v(t) - v_gps) / sigma_gps_speed.
  for (const solvers::SpeedFix& f : r.gps_speed) {
    out.Add("gps_speed", r.speed.SpeedAt(f.time_s) - f.speed_mps, "m/s",
            r.speed.gps_speed_sigma_mps);
  }
  // 4. Lever arm: (y_obs - b_y - kappa x_obs - omega Xdot - omegadot x_c) / sigma, sigma the
  // fit's (LeverArmResult::noise_sigma_mps2), on the samples the solver uses (forward speed at
  // least min_speed_mps).
  if (r.lever) {
    const solvers::LeverArmOptions lever_options;
    for (const solvers::LeverArmSample& l : r.lever_samples) {
      if (!(l.forward_speed_mps >= lever_options.min_speed_mps)) continue;
      out.Add("lateral_accel", solvers::LateralAccelLeft(*r.lever, l), "m/s^2",
              r.lever->noise_sigma_mps2);
    }
  }
  out.Finish();
  // 6. Joint smoother's IMU, magnetometer and zero-speed factors, whitened by the solver.
  for (const solvers::JointFactorFamily& f : r.joint.factor_families) {
    d.residual_families.push_back({"joint_" + f.name, "-", f.rows, f.rms_whitened});
  }
  output::CsvWriter s(w.Optimised("residual_rms.csv"), "residual_rms.csv");
  for (const run::ResidualFamily& f : d.residual_families) {
    s.Text(f.name).Integer(static_cast<long long>(f.count)).Number(f.rms_whitened).Text(f.unit);
    s.EndRow();
  }
  s.Close();
}

// Heading error against the GPS course per yaw source, at the compared GPS intervals.
void WriteHeadingErrors(const run::RunData& d, Writer& w) {
  const closed_form::ClosedFormResult& cf = d.closed_form;
  const closed_form::GpsVelocityResult& v = cf.gps_velocity;
  const pipeline::OptimiseResult& r = d.optimised.result;
  const metrics::HeadingOptions& options = d.options->metrics.heading;
  output::CsvWriter s(w.Top("heading_error.csv"), "heading_error.csv");
  auto one = [&](const std::string& name, const std::vector<double>& t,
                 const std::vector<double>& yaw) {
    const metrics::HeadingMetrics h =
        metrics::HeadingAgainstCourse(t, yaw, v.t_s, v.course_enu_rad, v.speed_mps, options);
    // The compared intervals: fast enough, plausible, yaw defined (HeadingAgainstCourse's rule).
    const std::vector<bool> plausible =
        metrics::PlausibleGpsIntervals(v.t_s, v.speed_mps, options.max_speed_change_mps2);
    std::vector<double> times;
    for (std::size_t i = 0; i < v.t_s.size(); ++i) {
      if (v.speed_mps[i] > options.min_speed_mps && plausible[i] &&
          std::isfinite(signal::InterpolateOne(t, yaw, v.t_s[i]))) {
        times.push_back(v.t_s[i]);
      }
    }
    for (std::size_t i = 0; i < h.residual_deg.size(); ++i) {
      s.Text(name).Number(times.size() == h.residual_deg.size() ? times[i] : kNaN);
      s.Number(h.residual_deg[i]).EndRow();
    }
  };
  if (cf.has_mag) {
    one("mag_raw", cf.imu.t_s, cf.mag_yaw.raw_yaw_enu_rad);
    one("mag_calibrated", cf.imu.t_s, cf.mag_yaw.calibrated_yaw_enu_rad);
    one("mag_ellipse_fit", r.t_s, UnwrapFinite(r.mag_yaw_enu_rad));
  }
  one("gyro", cf.imu.t_s, cf.gyro_yaw_rad);
  one("complementary", cf.imu.t_s, cf.complementary.yaw_enu_rad);
  if (cf.has_onboard) one("onboard", cf.imu.t_s, cf.onboard_yaw_rad);
  one("yaw_smoother", r.yaw.keyframe_time_s, d.optimised.yaw_unwrapped_rad);
  one("joint_smoother", r.joint.keyframe_time_s, d.optimised.joint_yaw_unwrapped_rad);
  s.Close();
}

void WriteOutages(const run::RunData& d, Writer& w) {
  output::CsvWriter s(w.Top("outage.csv"), "outage.csv");
  const metrics::MetricsTable& m = d.closed_form_metrics;
  for (double duration : d.options->metrics.outage.durations_s) {
    const std::string name = "outage_" + run::Number(duration) + "s";
    s.Text("closed_form_dr").Number(duration).Number(m.Get("gps_outage", name + "_count", "dr"));
    s.Number(m.Get("gps_outage", name + "_mean", "dr"));
    s.Number(m.Get("gps_outage", name + "_max", "dr")).Number(kNaN).EndRow();
  }
  for (const metrics::OutageDurationMetrics& o : d.optimised.outages) {
    s.Text("joint_smoother").Number(o.duration_s).Number(static_cast<double>(o.outages));
    s.Number(o.mean_error_m).Number(o.max_error_m).Number(o.mean_final_error_m).EndRow();
  }
  s.Close();
}

// holdout.csv: both held-out tracks at the withheld fixes (after the split), in the closed-form
// frame (metres east/north of the first GPS fix in UTM), with the fix and the distance to it.
void WriteHoldout(const run::RunData& d, Writer& w) {
  if (!d.optimised.holdout) return;
  output::CsvWriter s(w.Top("holdout.csv"), "holdout.csv");
  auto rows = [&s](const char* method, const pipeline::HoldoutTrack& t) {
    for (std::size_t i = 0; i < t.t_s.size(); ++i) {
      s.Text(method).Number(t.t_s[i]).Number(t.east_m[i]).Number(t.north_m[i]);
      s.Number(t.gps_east_m[i]).Number(t.gps_north_m[i]).Number(t.error_m[i]).EndRow();
    }
  };
  rows("closed_form_dr", d.optimised.holdout->closed_form);
  rows("joint_smoother", d.optimised.holdout_optimised_cf_frame);
  s.Close();
}

void WriteComparison(const run::RunData& d, Writer& w) {
  std::vector<ComparisonLine> lines;
  for (const run::ComparisonRow& r : d.comparison) {
    lines.push_back({r.group, r.metric, r.unit, r.closed_form_name, r.closed_form, r.optimised_name,
                     r.optimised, r.onboard, r.Best()});
  }
  WriteComparisonCsv(w.Top("comparison.csv"), lines);
  // The optimised constants (the closed form's are in closed_form/constants.csv) with their
  // 95 % intervals where known.
  std::map<std::string, std::pair<double, double>> intervals(d.intervals.begin(),
                                                             d.intervals.end());
  output::NameValueWriter c(w.Optimised("constants.csv"), "constants.csv");
  for (const metrics::MetricsRow& r : d.constants) {
    if (r.estimate != "optimised") continue;
    const auto it = intervals.find(r.metric);
    if (it == intervals.end()) {
      c.Add(r.metric, r.value, r.unit);
    } else {
      const auto [low, high] = it->second;
      c.Add(r.metric, r.value, r.unit, (high - low) / (2.0 * 1.96), low, high);
    }
  }
  c.Close();
}

// GeoJSON (RFC 7946: WGS84 longitude, latitude) LineStrings of the GPS track, the closed-form dead
// reckoning (aligned) and the joint smoother. Positions are metres east/north of the first fix in
// its UTM zone, so they go back through UTM (GeographicLib).
void WriteGeoJson(const run::RunData& d, Writer& w) {
  const closed_form::GpsArrays& g = d.closed_form.gps;
  const bool northern = d.drive.gps.fixes.empty() || d.drive.gps.fixes.front().latitude_deg >= 0;
  std::ofstream s = Open(w.Path("trajectories.geojson"));
  s << std::setprecision(10) << "{\"type\":\"FeatureCollection\",\"features\":[";
  bool first_feature = true;
  // A point UTM cannot hold (an estimate that drifted hundreds of km, e.g. dead reckoning across
  // the pause between two recordings of one log) is left out, counted in the feature's
  // `points_outside_utm` and said on stderr.
  auto line = [&](const std::string& name, const std::vector<double>& t,
                  const std::vector<double>& east, const std::vector<double>& north,
                  double min_spacing_s) {
    std::ostringstream coordinates;
    coordinates << std::setprecision(10);
    std::size_t outside = 0;
    double last_t = -INFINITY;
    for (std::size_t i = 0; i < east.size(); ++i) {
      if (!std::isfinite(east[i]) || !std::isfinite(north[i]) || t[i] - last_t < min_spacing_s) {
        continue;
      }
      last_t = t[i];
      Eigen::Vector2d ll;
      try {
        ll = UtmToLatLon(
            {g.origin_easting_m + east[i], g.origin_northing_m + north[i], g.utm_zone, northern});
      } catch (const std::exception&) {  // GeographicLib: outside the zone's range
        ++outside;
        continue;
      }
      coordinates << (coordinates.tellp() > 0 ? "," : "") << '[' << ll.y() << ',' << ll.x() << ']';
    }
    if (outside > 0) {
      std::cerr << "warning: trajectories.geojson: " << outside << " points of " << name
                << " lie outside UTM's range (a drifted estimate) and are left out\n";
    }
    s << (first_feature ? "" : ",") << "\n{\"type\":\"Feature\",\"properties\":{\"name\":\"" << name
      << "\",\"points_outside_utm\":" << outside
      << "},\"geometry\":{\"type\":\"LineString\",\"coordinates\":[" << coordinates.str() << "]}}";
    first_feature = false;
  };
  line("gps", g.t_s, g.east_m, g.north_m, 0.0);
  const closed_form::DeadReckoningResult& dr = d.closed_form.dead_reckoning;
  if (dr.aligned) {
    line("closed_form_dead_reckoning", d.closed_form.imu.t_s, dr.east_aligned_m, dr.north_aligned_m,
         0.2);
  }
  line("joint_smoother", d.optimised.result.joint.keyframe_time_s, d.optimised.joint_east_m,
       d.optimised.joint_north_m, 0.0);
  s << "\n]}\n";
}

}  // namespace

namespace {

// The learned constants' keys in calibration.cfg (optional on reading): key, unit, field.
struct ConstantKey {
  const char* key;
  const char* unit;
  double pipeline::LearnedConstants::*field;
};
constexpr ConstantKey kConstantKeys[] = {
    {"joint-heading-offset", "rad", &pipeline::LearnedConstants::heading_offset_rad},
    {"joint-lever-arm", "m", &pipeline::LearnedConstants::lever_arm_m},
    {"joint-mount-yaw", "rad", &pipeline::LearnedConstants::mount_yaw_rad},
    {"joint-lateral-accel-bias", "m/s^2", &pipeline::LearnedConstants::lateral_accel_bias_mps2},
    {"joint-mount-pitch", "rad", &pipeline::LearnedConstants::mount_pitch_rad},
    {"joint-mount-roll", "rad", &pipeline::LearnedConstants::mount_roll_rad},
    {"joint-gyro-x-bias", "rad/s", &pipeline::LearnedConstants::gyro_x_bias_radps},
    {"joint-gyro-y-bias", "rad/s", &pipeline::LearnedConstants::gyro_y_bias_radps},
    {"joint-gps-latency", "s", &pipeline::LearnedConstants::gps_latency_s},
    {"joint-mag-tilt-gain", "-", &pipeline::LearnedConstants::mag_tilt_gain},
    {"joint-gyro-z-bias", "rad/s", &pipeline::LearnedConstants::gyro_z_bias_radps},
    {"joint-accel-bias", "m/s^2", &pipeline::LearnedConstants::accel_bias_mps2},
    {"joint-mag-heading-density", "rad/sqrt(Hz)",
     &pipeline::LearnedConstants::mag_heading_density_rad_per_sqrt_hz},
    {"joint-gyro-z-scale", "-", &pipeline::LearnedConstants::gyro_z_scale},
    {"joint-gyro-bias-walk", "rad/s^2/sqrt(Hz)",
     &pipeline::LearnedConstants::gyro_bias_walk_radps2_per_sqrt_hz},
    {"joint-mag-error-white-sigma", "rad", &pipeline::LearnedConstants::mag_error_white_sigma_rad},
    {"joint-mag-error-sigma", "rad", &pipeline::LearnedConstants::mag_error_sigma_rad},
    {"joint-mag-error-tau", "s", &pipeline::LearnedConstants::mag_error_tau_s},
};

}  // namespace

void WriteCalibrationFile(const std::string& path, const SavedCalibration& c) {
  std::ofstream s = Open(path);
  s << std::setprecision(17)
    << "# nav calibration, written by nav run. Read back with\n"
       "#   nav run --calibration-file calibration.cfg --drive DRIVE_LOG... --out DIR\n"
       "# Closed form (docs/closed-form.md steps 1-2): m' = B S R(theta) (m - C)\n"
    << "closed-form-center-x = " << c.closed_form.center_x_tesla << "   # [T]\n"
    << "closed-form-center-y = " << c.closed_form.center_y_tesla << "   # [T]\n"
    << "closed-form-theta = " << c.closed_form.theta_rad << "   # [rad]\n"
    << "closed-form-sigma = " << c.closed_form.sigma << "   # major/minor [-]\n"
    << "closed-form-rotate-back = " << (c.closed_form.rotate_back ? 1 : 0) << "\n"
    << "# Ellipse fit (docs/solvers/mag-calibration.md): u = W (m - c), |u| = F\n"
    << "hard-iron-x = " << c.hard_iron_x_tesla << "   # [T]\n"
    << "hard-iron-y = " << c.hard_iron_y_tesla << "   # [T]\n"
    << "soft-iron-w11 = " << c.w11 << "\nsoft-iron-w12 = " << c.w12 << "\nsoft-iron-w22 = " << c.w22
    << "\n"
    << "field = " << c.field_tesla << "   # horizontal field [T]\n"
    << "# Joint smoother: yaw = magnetic yaw + heading offset; lever arm x_c\n"
    << "heading-offset = " << c.heading_offset_rad << "   # [rad]\n"
    << "lever-arm = " << c.lever_arm_m << "   # [m]\n"
    << "# Joint smoother's learned constants (docs/solvers/optimise.md, \"Calibrate on one drive, "
       "navigate "
       "another\"); nav run/compare/optimise --calibration-file start from them, and hold them "
       "with --gps-mode none\n";
  for (const ConstantKey& k : kConstantKeys) {
    const double value = c.joint.*k.field;
    if (std::isfinite(value)) s << k.key << " = " << value << "   # [" << k.unit << "]\n";
  }
  if (!s) throw FileError(path, "write failed");
}

SavedCalibration ReadCalibrationFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw FileError(path,
                    "cannot open the calibration file (nav run writes calibration.cfg into its "
                    "output folder)");
  }
  std::map<std::string, double> values;
  std::map<std::string, int> line_of;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string text = line.substr(0, line.find('#'));
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto eq = text.find('=');
    std::string key = eq == std::string::npos ? "" : text.substr(0, eq);
    key.erase(key.find_last_not_of(" \t") + 1);
    key.erase(0, key.find_first_not_of(" \t"));
    double value = kNaN;
    try {
      std::size_t used = 0;
      value = std::stod(text.substr(eq + 1), &used);
    } catch (const std::exception&) {
      value = kNaN;
    }
    if (key.empty() || !std::isfinite(value)) {
      throw FileErrorAtLine(path, number, "expected 'key = number', got '" + line + "'");
    }
    values[key] = value;
    line_of[key] = number;
  }
  const char* const fixed_keys[] = {"closed-form-center-x",
                                    "closed-form-center-y",
                                    "closed-form-theta",
                                    "closed-form-sigma",
                                    "closed-form-rotate-back",
                                    "hard-iron-x",
                                    "hard-iron-y",
                                    "soft-iron-w11",
                                    "soft-iron-w12",
                                    "soft-iron-w22",
                                    "field",
                                    "heading-offset",
                                    "lever-arm"};
  for (const auto& [key, number] : line_of) {
    const bool known = std::any_of(std::begin(fixed_keys), std::end(fixed_keys),
                                   [&key = key](const char* k) { return key == k; }) ||
                       std::any_of(std::begin(kConstantKeys), std::end(kConstantKeys),
                                   [&key = key](const ConstantKey& k) { return key == k.key; });
    if (!known) {
      throw FileErrorAtLine(path, number,
                            "unknown key '" + key + "' (nav run writes the keys it reads)");
    }
  }
  auto get = [&](const std::string& key) {
    const auto it = values.find(key);
    if (it == values.end()) throw FileError(path, "missing key '" + key + "'");
    return it->second;
  };
  SavedCalibration c;
  c.closed_form.center_x_tesla = get("closed-form-center-x");
  c.closed_form.center_y_tesla = get("closed-form-center-y");
  c.closed_form.theta_rad = get("closed-form-theta");
  c.closed_form.sigma = get("closed-form-sigma");
  c.closed_form.rotate_back = get("closed-form-rotate-back") != 0.0;
  c.hard_iron_x_tesla = get("hard-iron-x");
  c.hard_iron_y_tesla = get("hard-iron-y");
  c.w11 = get("soft-iron-w11");
  c.w12 = get("soft-iron-w12");
  c.w22 = get("soft-iron-w22");
  c.field_tesla = get("field");
  c.heading_offset_rad = get("heading-offset");
  c.lever_arm_m = get("lever-arm");
  for (const ConstantKey& k : kConstantKeys) {
    const auto it = values.find(k.key);
    if (it != values.end()) c.joint.*k.field = it->second;
  }
  return c;
}

namespace run {

void WriteExports(RunData& d, const std::string& dir) {
  Writer w(d, dir);
  WriteMagnetometer(d, w);
  WriteDriveSeries(d, w);
  WriteResiduals(d, w);
  WriteHeadingErrors(d, w);
  WriteOutages(d, w);
  WriteHoldout(d, w);
  WriteComparison(d, w);
  WriteGeoJson(d, w);
  SavedCalibration saved;
  saved.closed_form = d.closed_form.calibration.calibration;
  const pipeline::OptimiseResult& r = d.optimised.result;
  const solvers::MagCalibration2d& c = r.mag.calibration;
  saved.hard_iron_x_tesla = c.hard_iron_tesla.x();
  saved.hard_iron_y_tesla = c.hard_iron_tesla.y();
  saved.w11 = c.soft_iron(0, 0);
  saved.w12 = c.soft_iron(0, 1);
  saved.w22 = c.soft_iron(1, 1);
  saved.field_tesla = c.field_tesla;
  saved.heading_offset_rad = r.joint.Global(solvers::JointGlobal::kHeadingOffset);
  saved.lever_arm_m = r.lever ? r.lever->x_c_m : kNaN;
  saved.joint = pipeline::LearnedConstantsOf(r.joint, r.joint_options);
  WriteCalibrationFile(w.Path("calibration.cfg"), saved);
  std::ofstream marker = Open(w.Path("nav-run.txt"));
  marker << "A complete nav run output folder (written last but the report).\n";
}

std::string FindPlotScript(const RunOptions& options) {
  if (!options.plot_script.empty()) {
    return fs::exists(options.plot_script) ? options.plot_script : "";
  }
  std::vector<fs::path> candidates;
  std::error_code error;
  fs::path exe = fs::canonical("/proc/self/exe", error);
  if (error && !options.executable_path.empty()) exe = fs::absolute(options.executable_path);
  // Build tree: <src>/build/tools/nav -> <src>/tools/plot; the source dir as configured; install:
  // <prefix>/bin/nav -> <prefix>/share/nav/nav_plot.py.
  for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path();
       dir = dir.parent_path()) {
    candidates.push_back(dir / "tools" / "plot" / "nav_plot.py");
    candidates.push_back(dir / "share" / "nav" / "nav_plot.py");
  }
#ifdef NAV_SOURCE_DIR
  candidates.push_back(fs::path(NAV_SOURCE_DIR) / "tools" / "plot" / "nav_plot.py");
#endif
  for (const fs::path& p : candidates) {
    if (fs::exists(p, error)) return p.string();
  }
  return "";
}

}  // namespace run

}  // namespace nav::cli
