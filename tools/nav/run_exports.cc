// The files `nav run` writes beside the closed-form ones (docs/usage.md lists every column).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "nav/core/error.h"
#include "nav/geo/geodesy.h"
#include "nav/metrics/closed_form_output.h"
#include "nav/signal/signal.h"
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

void WriteMagnetometer(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  const solvers::MagCalibration2d& c = o.mag_calibration;
  std::ofstream p = w.Open("optimised/mag_calibration.csv");
  p << "name,value,unit\n"
    << "fit_type," << (o.mag_fit ? solvers::MagFitTypeName(o.mag_fit->fit_type) : "file")
    << ",-\nhard_iron_x," << c.hard_iron_tesla.x() << ",T\nhard_iron_y," << c.hard_iron_tesla.y()
    << ",T\nsoft_iron_w11," << c.soft_iron(0, 0) << ",-\nsoft_iron_w12," << c.soft_iron(0, 1)
    << ",-\nsoft_iron_w22," << c.soft_iron(1, 1) << ",-\nfield_horizontal," << c.field_tesla
    << ",T\n";
  if (o.mag_fit) {
    p << "samples," << o.mag_fit->samples << ",-\noutliers," << o.mag_fit->outliers
      << ",-\nrms_distance," << o.mag_fit->rms_distance_tesla << ",T\n";
  }
  if (!d.has_circles) return;
  // Per circles sample: raw, calibrated u = W (m - c), and the residual distance
  // d = (|u| - F) |u| / |W u| [T] (the fit's residual before whitening).
  const closed_form::ImuArrays& ci = d.closed_form.circles;
  std::ofstream s = w.Open("optimised/mag_fit.csv");
  s << "t_s,mag_x_raw_T,mag_y_raw_T,mag_x_calibrated_T,mag_y_calibrated_T,distance_T\n";
  for (std::size_t i = 0; i < ci.size(); ++i) {
    const Eigen::Vector2d m(ci.mag_x_tesla[i], ci.mag_y_tesla[i]);
    if (!m.allFinite()) continue;
    const Eigen::Vector2d u = c.soft_iron * (m - c.hard_iron_tesla);
    const double wu = (c.soft_iron * u).norm();
    const double dist = wu > 0.0 ? (u.norm() - c.field_tesla) * u.norm() / wu : kNaN;
    s << ci.t_s[i] << ',' << m.x() << ',' << m.y() << ',' << u.x() << ',' << u.y() << ',' << dist
      << '\n';
  }
}

void WriteDriveSeries(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  const closed_form::ImuArrays& imu = d.closed_form.imu;
  {
    std::ofstream s = w.Open("optimised/mag_yaw.csv");
    s << "t_s,yaw_mag_optimised_rad\n";
    for (std::size_t i = 0; i < imu.size(); ++i) s << imu.t_s[i] << ',' << o.mag_yaw_rad[i] << '\n';
  }
  {
    std::ofstream s = w.Open("optimised/yaw.csv");
    s << "t_s,yaw_enu_rad,gyro_bias_radps\n";
    for (std::size_t i = 0; i < o.yaw.keyframe_time_s.size(); ++i) {
      s << o.yaw.keyframe_time_s[i] << ',' << o.yaw_unwrapped_rad[i] << ','
        << o.yaw.gyro_bias_radps[i] << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/speed.csv");
    s << "t_s,speed_mps,accel_bias_mps2\n";
    for (std::size_t i = 0; i < o.speed.keyframe_time_s.size(); ++i) {
      s << o.speed.keyframe_time_s[i] << ',' << o.speed.speed_mps[i] << ','
        << o.speed.BiasAt(o.speed.keyframe_time_s[i]) << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/bias_segments.csv");
    s << "start_s,end_s,bias_mps2,sigma_mps2,observable\n";
    for (const solvers::BiasSegment& b : o.speed.biases) {
      s << b.start_s << ',' << b.end_s << ',' << b.bias_mps2 << ',' << b.sigma_mps2 << ','
        << (b.observable ? 1 : 0) << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/trajectory.csv");
    s << "t_s,east_m,north_m,yaw_enu_rad,speed_mps,gyro_bias_radps,accel_bias_mps2\n";
    for (std::size_t i = 0; i < o.joint.keyframe_time_s.size(); ++i) {
      s << o.joint.keyframe_time_s[i] << ',' << o.joint_east_m[i] << ',' << o.joint_north_m[i]
        << ',' << o.joint_yaw_unwrapped_rad[i] << ',' << o.joint.speed_mps[i] << ','
        << o.joint.gyro_bias_radps[i] << ',' << o.joint.accel_bias_mps2[i] << '\n';
    }
  }
  {
    std::ofstream s = w.Open("optimised/gps_fixes.csv");
    s << "t_s,east_m,north_m,hdop,sigma_m\n";
    for (const solvers::PlanarGpsFix& f : o.gps) {
      s << f.time_s << ',' << f.enu_m.x() << ',' << f.enu_m.y() << ',' << f.hdop << ','
        << d.options->optimise.gps_sigma_m * f.hdop << '\n';
    }
  }
  metrics::WriteTum(w.Path("optimised/trajectory_joint.tum"), d.closed_form.t0_ns,
                    o.joint.keyframe_time_s, o.joint_east_m, o.joint_north_m, o.joint.yaw_enu_rad);
}

// Residuals at the solution, per factor family, in the factor's unit (recomputed from the
// estimates; robust losses not applied).
void WriteResiduals(const run::RunData& d, Writer& w) {
  const run::Optimised& o = d.optimised;
  std::ofstream s = w.Open("optimised/residuals.csv");
  s << "family,residual,unit\n";
  if (d.has_circles) {
    const closed_form::ImuArrays& ci = d.closed_form.circles;
    const solvers::MagCalibration2d& c = o.mag_calibration;
    for (std::size_t i = 0; i < ci.size(); ++i) {
      const Eigen::Vector2d m(ci.mag_x_tesla[i], ci.mag_y_tesla[i]);
      if (!m.allFinite()) continue;
      const Eigen::Vector2d u = c.soft_iron * (m - c.hard_iron_tesla);
      const double wu = (c.soft_iron * u).norm();
      if (wu > 0.0)
        s << "magnetometer_distance," << (u.norm() - c.field_tesla) * u.norm() / wu * 1e6
          << ",uT\n";
    }
  }
  // Heading: wrap(psi_i - (psi_mag(t_i) + offset)).
  const double offset = -d.options->optimise.declination_deg / kDegPerRad;
  for (std::size_t i = 0; i < o.yaw.keyframe_time_s.size(); ++i) {
    const double mag =
        signal::InterpolateOne(d.closed_form.imu.t_s, o.mag_yaw_rad, o.yaw.keyframe_time_s[i]);
    if (std::isfinite(mag)) {
      s << "magnetic_heading," << Wrap(o.yaw.yaw_enu_rad[i] - mag - offset) * kDegPerRad
        << ",deg\n";
    }
  }
  for (const solvers::PlanarGpsFix& f : o.gps) {
    const Eigen::Vector2d r = o.joint.PositionAt(f.time_s) - f.enu_m;
    s << "gps_position_east," << r.x() << ",m\ngps_position_north," << r.y() << ",m\n";
  }
  for (const solvers::SpeedFix& f : o.gps_speed) {
    s << "gps_speed," << o.speed.SpeedAt(f.time_s) - f.speed_mps << ",m/s\n";
  }
  if (o.lever) {
    for (const solvers::LeverArmSample& l : o.lever_samples) {
      if (l.forward_speed_mps < 1.0) continue;  // the solver's min_speed_mps
      s << "lateral_accel,"
        << l.lateral_accel_mps2 - o.lever->b_y_mps2 - l.yaw_rate_radps * l.forward_speed_mps -
               l.yaw_accel_radps2 * o.lever->x_c_m
        << ",m/s^2\n";
    }
  }
}

// Heading error against the GPS course per yaw source, at the compared GPS intervals.
void WriteHeadingErrors(const run::RunData& d, Writer& w) {
  const closed_form::ClosedFormResult& cf = d.closed_form;
  const closed_form::GpsVelocityResult& v = cf.gps_velocity;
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
    one("mag_ellipse_fit", cf.imu.t_s, d.optimised.mag_yaw_rad);
  }
  one("gyro", cf.imu.t_s, cf.gyro_yaw_rad);
  one("complementary", cf.imu.t_s, cf.complementary.yaw_enu_rad);
  if (cf.has_onboard) one("onboard", cf.imu.t_s, cf.onboard_yaw_rad);
  one("yaw_smoother", d.optimised.yaw.keyframe_time_s, d.optimised.yaw_unwrapped_rad);
  one("joint_smoother", d.optimised.joint.keyframe_time_s, d.optimised.joint_yaw_unwrapped_rad);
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
  auto line = [&](const std::string& name, const std::vector<double>& t,
                  const std::vector<double>& east, const std::vector<double>& north,
                  double min_spacing_s) {
    s << (first_feature ? "" : ",") << "\n{\"type\":\"Feature\",\"properties\":{\"name\":\"" << name
      << "\"},\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
    first_feature = false;
    bool first = true;
    double last_t = -INFINITY;
    for (std::size_t i = 0; i < east.size(); ++i) {
      if (!std::isfinite(east[i]) || !std::isfinite(north[i]) || t[i] - last_t < min_spacing_s) {
        continue;
      }
      last_t = t[i];
      const Eigen::Vector2d ll = UtmToLatLon(
          {g.origin_easting_m + east[i], g.origin_northing_m + north[i], g.utm_zone, northern});
      s << (first ? "" : ",") << '[' << ll.y() << ',' << ll.x() << ']';
      first = false;
    }
    s << "]}}";
  };
  line("gps", g.t_s, g.east_m, g.north_m, 0.0);
  const closed_form::DeadReckoningResult& dr = d.closed_form.dead_reckoning;
  if (dr.aligned) {
    line("closed_form_dead_reckoning", d.closed_form.imu.t_s, dr.east_aligned_m, dr.north_aligned_m,
         0.2);
  }
  line("joint_smoother", d.optimised.joint.keyframe_time_s, d.optimised.joint_east_m,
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
    << "# Ellipse fit (docs/solvers.md 1): u = W (m - c), |u| = F\n"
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
  const solvers::MagCalibration2d& c = d.optimised.mag_calibration;
  saved.hard_iron_x_tesla = c.hard_iron_tesla.x();
  saved.hard_iron_y_tesla = c.hard_iron_tesla.y();
  saved.w11 = c.soft_iron(0, 0);
  saved.w12 = c.soft_iron(0, 1);
  saved.w22 = c.soft_iron(1, 1);
  saved.field_tesla = c.field_tesla;
  saved.heading_offset_rad = d.optimised.joint.heading_offset_rad;
  saved.lever_arm_m = d.optimised.lever ? d.optimised.lever->x_c_m : kNaN;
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
