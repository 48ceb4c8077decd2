// The files `nav run` writes beside the closed-form ones (docs/usage.md lists every column).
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
#include "nav/metrics/closed_form_output.h"
#include "nav/signal/signal.h"
#include "nav/solvers/gps_error_model.h"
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

class Writer {
 public:
  Writer(run::RunData& data, std::string dir) : data_(data), dir_(std::move(dir)) {}
  std::ofstream Open(const std::string& relative) {
    const fs::path path = fs::path(dir_) / relative;
    fs::create_directories(path.parent_path());
    data_.files.push_back(relative);
    return nav::cli::Open(path.string());
  }
  std::string Path(const std::string& relative) {
    const fs::path path = fs::path(dir_) / relative;
    fs::create_directories(path.parent_path());
    data_.files.push_back(relative);
    return path.string();
  }

 private:
  run::RunData& data_;
  std::string dir_;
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
  const solvers::MagCalibrationResult<2>& fit = o.result.mag;
  const solvers::MagCalibration2d& c = fit.calibration;
  std::ofstream p = w.Open("optimised/mag_calibration.csv");
  p << "name,value,unit\n"
    << "fit_type," << (o.mag_fitted ? solvers::MagFitTypeName(fit.fit_type) : "file")
    << ",-\nhard_iron_x," << c.hard_iron_tesla.x() << ",T\nhard_iron_y," << c.hard_iron_tesla.y()
    << ",T\nsoft_iron_w11," << c.soft_iron(0, 0) << ",-\nsoft_iron_w12," << c.soft_iron(0, 1)
    << ",-\nsoft_iron_w22," << c.soft_iron(1, 1) << ",-\nfield_horizontal," << c.field_tesla
    << ",T\n";
  if (o.mag_fitted) {
    p << "samples," << fit.samples << ",-\noutliers," << fit.outliers << ",-\nrms_distance,"
      << fit.rms_distance_tesla << ",T\nnoise_sigma," << fit.noise_sigma_tesla << ",T\n";
  }
  if (!d.has_circles) return;
  // Per circles sample: raw, calibrated u = W (m - c), and the residual distance d [T] (the
  // fit's residual before whitening).
  const closed_form::ImuArrays& ci = d.closed_form.circles;
  std::ofstream s = w.Open("optimised/mag_fit.csv");
  s << "t_s,mag_x_raw_T,mag_y_raw_T,mag_x_calibrated_T,mag_y_calibrated_T,distance_T\n";
  for (std::size_t i = 0; i < ci.size(); ++i) {
    const Eigen::Vector2d m(ci.mag_x_tesla[i], ci.mag_y_tesla[i]);
    if (!m.allFinite()) continue;
    const Eigen::Vector2d u = c.soft_iron * (m - c.hard_iron_tesla);
    s << ci.t_s[i] << ',' << m.x() << ',' << m.y() << ',' << u.x() << ',' << u.y() << ','
      << MagDistance(c, m) << '\n';
  }
}

void WriteDriveSeries(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  const solvers::OptimiseResult& r = o.result;
  {
    const std::vector<double> yaw = UnwrapFinite(r.mag_yaw_enu_rad);
    std::ofstream s = w.Open("optimised/mag_yaw.csv");
    s << "t_s,yaw_mag_optimised_rad\n";
    for (std::size_t i = 0; i < r.t_s.size(); ++i) s << r.t_s[i] << ',' << yaw[i] << '\n';
  }
  {
    std::ofstream s = w.Open("optimised/yaw.csv");
    s << "t_s,yaw_enu_rad,gyro_bias_radps\n";
    for (std::size_t i = 0; i < r.yaw.keyframe_time_s.size(); ++i) {
      s << r.yaw.keyframe_time_s[i] << ',' << o.yaw_unwrapped_rad[i] << ','
        << r.yaw.gyro_bias_radps[i] << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/speed.csv");
    s << "t_s,speed_mps,accel_bias_mps2\n";
    for (std::size_t i = 0; i < r.speed.keyframe_time_s.size(); ++i) {
      s << r.speed.keyframe_time_s[i] << ',' << r.speed.speed_mps[i] << ','
        << r.speed.BiasAt(r.speed.keyframe_time_s[i]) << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/bias_segments.csv");
    s << "start_s,end_s,bias_mps2,sigma_mps2,observable\n";
    for (const solvers::BiasSegment& b : r.speed.biases) {
      s << b.start_s << ',' << b.end_s << ',' << b.bias_mps2 << ',' << b.sigma_mps2 << ','
        << (b.observable ? 1 : 0) << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/trajectory.csv");
    s << "t_s,east_m,north_m,yaw_enu_rad,speed_mps,gyro_bias_radps,accel_bias_mps2\n";
    for (std::size_t i = 0; i < r.joint.keyframe_time_s.size(); ++i) {
      s << r.joint.keyframe_time_s[i] << ',' << o.joint_east_m[i] << ',' << o.joint_north_m[i]
        << ',' << o.joint_yaw_unwrapped_rad[i] << ',' << r.joint.speed_mps[i] << ','
        << r.joint.gyro_bias_radps[i] << ',' << r.joint.accel_bias_mps2[i] << '\n';
    }
  }
  {
    // The joint smoother's marginal position covariance at the keyframes it was computed for
    // (closed-form frame, like trajectory.csv); only the header when the smoother gave none.
    std::ofstream s = w.Open("optimised/position_covariance.csv");
    s << "t_s,east_m,north_m,cov_ee_m2,cov_en_m2,cov_nn_m2\n";
    for (std::size_t i = 0; i < o.joint_position_covariance_m2.size(); ++i) {
      const std::size_t k = r.joint.covariance_keyframes[i];
      const Eigen::Matrix2d& c = o.joint_position_covariance_m2[i];
      s << r.joint.keyframe_time_s[k] << ',' << o.joint_east_m[k] << ',' << o.joint_north_m[k]
        << ',' << c(0, 0) << ',' << c(0, 1) << ',' << c(1, 1) << '\n';
    }
  }
  if (!r.joint.gps_bias_enu_m.empty()) {
    std::ofstream s = w.Open("optimised/gps_error.csv");
    solvers::WriteGpsErrorStates(r.joint, s);
  }
  {
    std::ofstream s = w.Open("optimised/gps_fixes.csv");
    s << "t_s,east_m,north_m,hdop,sigma_m\n";
    for (std::size_t i = 0; i < r.gps.size(); ++i) {
      const solvers::PlanarGpsFix& f = r.gps[i];
      s << f.time_s << ',' << o.gps_east_m[i] << ',' << o.gps_north_m[i] << ',' << f.hdop << ','
        << r.GpsFixSigma(f) << '\n';
    }
  }
  metrics::WriteTum(w.Path("optimised/trajectory_joint.tum"), d.closed_form.t0_ns,
                    r.joint.keyframe_time_s, o.joint_east_m, o.joint_north_m, r.joint.yaw_enu_rad);
}

// Residuals at the solution per factor family, recomputed from the estimates (robust losses not
// applied), in the factor's unit and whitened by the sigma the problem weights it with
// (whitened = residual / sigma, dimensionless: ~N(0, 1) for a family whose sigma fits the data).
class Residuals {
 public:
  Residuals(std::ofstream out, std::vector<run::ResidualFamily>* families)
      : out_(std::move(out)), families_(families) {
    out_ << "family,residual,unit,sigma,whitened\n";
  }
  void Add(const std::string& family, double residual, const std::string& unit, double sigma) {
    if (!std::isfinite(residual) || !(sigma > 0.0)) return;
    const double whitened = residual / sigma;
    out_ << family << ',' << residual << ',' << unit << ',' << sigma << ',' << whitened << '\n';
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
    for (run::ResidualFamily& f : *families_) {
      f.rms_whitened = f.count > 0 ? std::sqrt(f.rms_whitened / f.count) : kNaN;
    }
  }

 private:
  std::ofstream out_;
  std::vector<run::ResidualFamily>* families_;
};

void WriteResiduals(run::RunData& d, Writer& w) {
  const solvers::OptimiseResult& r = d.optimised.result;
  d.residual_families.clear();
  Residuals out(w.Open("optimised/residuals.csv"), &d.residual_families);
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
  std::ofstream s = w.Open("optimised/residual_rms.csv");
  s << "family,count,rms_whitened,unit\n";
  for (const run::ResidualFamily& f : d.residual_families) {
    s << f.name << ',' << f.count << ',' << f.rms_whitened << ',' << f.unit << '\n';
  }
}

// Heading error against the GPS course per yaw source, at the compared GPS intervals.
void WriteHeadingErrors(const run::RunData& d, Writer& w) {
  const closed_form::ClosedFormResult& cf = d.closed_form;
  const closed_form::GpsVelocityResult& v = cf.gps_velocity;
  const solvers::OptimiseResult& r = d.optimised.result;
  const metrics::HeadingOptions& options = d.options->metrics.heading;
  std::ofstream s = w.Open("heading_error.csv");
  s << "source,t_s,error_deg\n";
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
      s << name << ',' << (times.size() == h.residual_deg.size() ? times[i] : kNaN) << ','
        << h.residual_deg[i] << '\n';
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
}

void WriteOutages(const run::RunData& d, Writer& w) {
  std::ofstream s = w.Open("outage.csv");
  s << "method,duration_s,outages,mean_error_m,max_error_m,mean_final_error_m\n";
  const metrics::MetricsTable& m = d.closed_form_metrics;
  for (double duration : d.options->metrics.outage.durations_s) {
    const std::string name = "outage_" + run::Number(duration) + "s";
    s << "closed_form_dr," << duration << ',' << m.Get("gps_outage", name + "_count", "dr") << ','
      << m.Get("gps_outage", name + "_mean", "dr") << ','
      << m.Get("gps_outage", name + "_max", "dr") << ",nan\n";
  }
  for (const metrics::OutageDurationMetrics& o : d.optimised.outages) {
    s << "joint_smoother," << o.duration_s << ',' << o.outages << ',' << o.mean_error_m << ','
      << o.max_error_m << ',' << o.mean_final_error_m << '\n';
  }
}

void WriteComparison(const run::RunData& d, Writer& w) {
  std::ofstream s = w.Open("comparison.csv");
  s << "group,metric,unit,closed_form_estimate,closed_form,optimised_estimate,optimised,onboard,"
       "best\n";
  for (const run::ComparisonRow& r : d.comparison) {
    s << r.group << ',' << r.metric << ',' << r.unit << ',' << r.closed_form_name << ','
      << run::Number(r.closed_form) << ',' << r.optimised_name << ',' << run::Number(r.optimised)
      << ',' << run::Number(r.onboard) << ',' << r.Best() << '\n';
  }
  std::ofstream c = w.Open("constants.csv");
  c << "name,estimate,value,unit,ci95\n";
  std::map<std::string, std::string> intervals(d.intervals.begin(), d.intervals.end());
  for (const metrics::MetricsRow& r : d.constants) {
    const auto it = r.estimate == "optimised" ? intervals.find(r.metric) : intervals.end();
    c << r.metric << ',' << r.estimate << ',' << run::Number(r.value) << ',' << r.unit << ",\""
      << (it != intervals.end() ? it->second : "") << "\"\n";
  }
}

// GeoJSON (RFC 7946: WGS84 longitude, latitude) LineStrings of the GPS track, the closed-form dead
// reckoning (aligned) and the joint smoother. Positions are metres east/north of the first fix in
// its UTM zone, so they go back through UTM (GeographicLib).
void WriteGeoJson(const run::RunData& d, Writer& w) {
  const closed_form::GpsArrays& g = d.closed_form.gps;
  const bool northern = d.drive.gps.fixes.empty() || d.drive.gps.fixes.front().latitude_deg >= 0;
  std::ofstream s = w.Open("trajectories.geojson");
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
    << "lever-arm = " << c.lever_arm_m << "   # [m]\n";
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
  WriteComparison(d, w);
  WriteGeoJson(d, w);
  SavedCalibration saved;
  saved.closed_form = d.closed_form.calibration.calibration;
  const solvers::OptimiseResult& r = d.optimised.result;
  const solvers::MagCalibration2d& c = r.mag.calibration;
  saved.hard_iron_x_tesla = c.hard_iron_tesla.x();
  saved.hard_iron_y_tesla = c.hard_iron_tesla.y();
  saved.w11 = c.soft_iron(0, 0);
  saved.w12 = c.soft_iron(0, 1);
  saved.w22 = c.soft_iron(1, 1);
  saved.field_tesla = c.field_tesla;
  saved.heading_offset_rad = r.joint.heading_offset_rad;
  saved.lever_arm_m = r.lever ? r.lever->x_c_m : kNaN;
  WriteCalibrationFile(w.Path("calibration.cfg"), saved);
  std::ofstream marker = w.Open("nav-run.txt");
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
