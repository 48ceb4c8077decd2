#include "nav/output/output_files.h"

#include <string>

#include "nav/core/error.h"

namespace nav::output {

namespace {

using T = ColumnType;

// The frames (docs/conventions.md). Times t_s are seconds from the drive's first IMU sample (the
// circles recording's for its own series); TUM times are absolute Unix seconds.
// UTM offsets: metres east/north of the first GPS fix in its UTM zone (the zone and the fix's
// coordinates in constants.csv). Local ENU: metres east/north of the first GPS fix on its tangent
// plane. Yaw counter-clockwise from east in both.
constexpr std::string_view kUtmFrame = "UTM offsets of the first GPS fix; yaw ENU, unwrapped";
constexpr std::string_view kEnuFrame = "local ENU of the first GPS fix; yaw wrapped to [-pi, pi]";
constexpr std::string_view kNoFrame = "-";

ColumnSpec Time() { return {"t_s", "s", T::kNumber}; }
ColumnSpec Num(std::string_view name, std::string_view unit) {
  return {name, unit, T::kOptionalNumber};
}
ColumnSpec Req(std::string_view name, std::string_view unit) { return {name, unit, T::kNumber}; }
ColumnSpec Text(std::string_view name) { return {name, "-", T::kText}; }

FileSpec NameValue(std::string_view name, std::string_view frame, std::string_view what) {
  return {name, FileKind::kCsv, frame, what, NameValueColumns()};
}

FileSpec Tum(std::string_view name, std::string_view frame, std::string_view what) {
  return {name,
          FileKind::kTum,
          frame,
          what,
          {{"t", "s", T::kNumber},
           {"x", "m", T::kNumber},
           {"y", "m", T::kNumber},
           {"z", "m", T::kNumber},
           {"qx", "-", T::kNumber},
           {"qy", "-", T::kNumber},
           {"qz", "-", T::kNumber},
           {"qw", "-", T::kNumber}}};
}

FileSpec Other(std::string_view name, FileKind kind, std::string_view what) {
  return {name, kind, kNoFrame, what, {}};
}

std::vector<FileSpec> ClosedFormFiles() {
  return {
      {"calibration.csv",
       FileKind::kCsv,
       "magnetometer body frame (x forward, y left); t_s from the circles recording's first "
       "sample",
       "circles sample: raw, hard-iron corrected and calibrated horizontal field",
       {Time(), Num("mag_x_raw_T", "T"), Num("mag_y_raw_T", "T"), Num("mag_x_hard_iron_T", "T"),
        Num("mag_y_hard_iron_T", "T"), Num("mag_x_calibrated_T", "T"),
        Num("mag_y_calibrated_T", "T")}},
      {"yaw.csv",
       FileKind::kCsv,
       kUtmFrame,
       "IMU sample: the closed form's yaw series",
       {Time(), Num("yaw_mag_raw_rad", "rad"), Num("yaw_mag_calibrated_rad", "rad"),
        Num("yaw_gyro_rad", "rad"), Num("yaw_complementary_rad", "rad"),
        Num("cf_gyro_part_rad", "rad"), Num("cf_mag_part_rad", "rad"),
        Num("yaw_onboard_rad", "rad")}},
      {"forward_velocity.csv",
       FileKind::kCsv,
       "body x (forward)",
       "IMU sample: forward acceleration and speed through the closed form's steps",
       {Time(), Num("accel_x_mps2", "m/s^2"), Num("accel_aligned_mps2", "m/s^2"),
        Num("accel_corrected_mps2", "m/s^2"), Num("speed_raw_mps", "m/s"),
        Num("speed_offset_removed_mps", "m/s"), Num("speed_mps", "m/s"), Num("stationary", "-"),
        Num("accel_x_std_mps2", "m/s^2"), Num("gyro_std_radps", "rad/s"),
        Num("gps_speed_mps", "m/s")}},
      {"stationary_windows.csv",
       FileKind::kCsv,
       kNoFrame,
       "stop: its span and the bias and speed offset measured in it",
       {Req("start_s", "s"), Req("end_s", "s"), Num("accel_bias_mps2", "m/s^2"),
        Num("speed_offset_mps", "m/s")}},
      {"gps.csv",
       FileKind::kCsv,
       kUtmFrame,
       "GPS fix",
       {Time(), Req("east_m", "m"), Req("north_m", "m")}},
      {"gps_velocity.csv",
       FileKind::kCsv,
       kUtmFrame,
       "interval between consecutive fixes: speed and course",
       {Time(), Num("speed_mps", "m/s"), Num("course_enu_rad", "rad"), Num("dt_s", "s")}},
      {"lateral.csv",
       FileKind::kCsv,
       "body y (left)",
       "IMU sample: the lever-arm step's terms",
       {Time(), Num("omega_radps", "rad/s"), Num("speed_mps", "m/s"),
        Num("omega_xdot_mps2", "m/s^2"), Num("y_obs_mps2", "m/s^2"),
        Num("omega_dot_radps2", "rad/s^2"), Num("x_c_sample_m", "m")}},
      {"dead_reckoning.csv",
       FileKind::kCsv,
       kUtmFrame,
       "IMU sample: dead-reckoned velocity and position, raw and aligned to GPS",
       {Time(), Num("ve_mps", "m/s"), Num("vn_mps", "m/s"), Num("east_m", "m"), Num("north_m", "m"),
        Num("east_aligned_m", "m"), Num("north_aligned_m", "m")}},
      NameValue("constants.csv", kNoFrame,
                "estimated constant (closed form; nav run's optimised/ folder: the Ceres "
                "problems')"),
      {"metrics.csv",
       FileKind::kCsv,
       kNoFrame,
       "metric of docs/metrics.md for one estimate",
       {Text("group"), Text("metric"), Text("estimate"), Num("value", "-"), Text("unit")}},
      Other("warnings.txt", FileKind::kText, "one warning per line: code: message"),
      Tum("trajectory_dead_reckoning.tum", kUtmFrame,
          "closed-form dead reckoning, aligned to GPS (heading = its yaw + the alignment)"),
      Tum("trajectory_gps.tum", kUtmFrame, "GPS fixes, oriented by the course"),
  };
}

std::vector<FileSpec> OptimisedFiles() {
  return {
      NameValue("mag_calibration.csv", "magnetometer body frame (x forward, y left)",
                "magnetometer calibration u = W (m - c), |u| = F, and its fit"),
      NameValue("lever_arm.csv", "body x (forward)", "lever arm x_c and the lateral model's terms"),
      NameValue("joint_globals.csv", kNoFrame,
                "joint smoother global (held ones: sigma 0, interval = value)"),
      {"yaw_smoother.csv",
       FileKind::kCsv,
       kEnuFrame,
       "yaw smoother keyframe",
       {Time(), Req("yaw_enu_rad", "rad"), Req("gyro_bias_radps", "rad/s")}},
      {"speed.csv",
       FileKind::kCsv,
       "body x (forward)",
       "speed + bias problem keyframe (road_gravity_mps2 = g sin(grade), empty when not "
       "modelled)",
       {Time(), Req("speed_mps", "m/s"), Num("accel_bias_mps2", "m/s^2"),
        Num("road_gravity_mps2", "m/s^2")}},
      {"trajectory.csv",
       FileKind::kCsv,
       kEnuFrame,
       "joint smoother keyframe",
       {Time(), Req("east_m", "m"), Req("north_m", "m"), Req("yaw_enu_rad", "rad"),
        Req("speed_mps", "m/s"), Req("gyro_bias_radps", "rad/s"), Req("accel_bias_mps2", "m/s^2")}},
      Tum("trajectory.tum", kEnuFrame, "joint smoother keyframe"),
      {"position_covariance.csv",
       FileKind::kCsv,
       kEnuFrame,
       "joint smoother keyframe with a marginal position covariance (east, north)",
       {Time(), Req("east_m", "m"), Req("north_m", "m"), Req("cov_ee_m2", "m^2"),
        Req("cov_en_m2", "m^2"), Req("cov_nn_m2", "m^2")}},
      {"gps_error.csv",
       FileKind::kCsv,
       kEnuFrame,
       "GPS error state b_j (written when the GPS error states are on)",
       {Time(), Req("bias_east_m", "m"), Req("bias_north_m", "m")}},
      Other("summary.txt", FileKind::kText,
            "every Ceres summary, the magnetometer candidates and covariances, the GPS error "
            "model"),
  };
}

std::vector<FileSpec> RunFiles() {
  return {
      {"trajectory_utm.csv",
       FileKind::kCsv,
       kUtmFrame,
       "joint smoother keyframe in the closed form's frame (overlays its figures)",
       {Time(), Req("east_m", "m"), Req("north_m", "m"), Req("yaw_enu_rad", "rad")}},
      Tum("trajectory_utm.tum", kUtmFrame, "joint smoother keyframe in the closed form's frame"),
      {"position_covariance_utm.csv",
       FileKind::kCsv,
       kUtmFrame,
       "position_covariance.csv in the closed form's frame (J C J^T, J of ENU -> UTM offset)",
       {Time(), Req("east_m", "m"), Req("north_m", "m"), Req("cov_ee_m2", "m^2"),
        Req("cov_en_m2", "m^2"), Req("cov_nn_m2", "m^2")}},
      {"mag_fit.csv",
       FileKind::kCsv,
       "magnetometer body frame; t_s from the circles recording's first sample",
       "circles sample: raw, calibrated u = W (m - c), the fit's distance d",
       {Time(), Req("mag_x_raw_T", "T"), Req("mag_y_raw_T", "T"), Req("mag_x_calibrated_T", "T"),
        Req("mag_y_calibrated_T", "T"), Num("distance_T", "T")}},
      {"mag_yaw.csv",
       FileKind::kCsv,
       kUtmFrame,
       "IMU sample: magnetic yaw with the ellipse-fit calibration",
       {Time(), Num("yaw_mag_optimised_rad", "rad")}},
      {"bias_segments.csv",
       FileKind::kCsv,
       "body x (forward)",
       "accelerometer bias segment of the speed problem",
       {Req("start_s", "s"), Req("end_s", "s"), Num("bias_mps2", "m/s^2"),
        Num("sigma_mps2", "m/s^2"), Req("observable", "-")}},
      {"gps_fixes.csv",
       FileKind::kCsv,
       kUtmFrame,
       "GPS fix the joint smoother used, with its sigma",
       {Time(), Req("east_m", "m"), Req("north_m", "m"), Num("hdop", "-"), Num("sigma_m", "m")}},
      {"residuals.csv",
       FileKind::kCsv,
       kNoFrame,
       "factor residual at the solution, and whitened (residual / sigma)",
       {Text("family"), Req("residual", "-"), Text("unit"), Req("sigma", "-"),
        Req("whitened", "-")}},
      {"residual_rms.csv",
       FileKind::kCsv,
       kNoFrame,
       "factor family: RMS of its whitened residuals",
       {Text("family"), Req("count", "-"), Num("rms_whitened", "-"), Text("unit")}},
      {"heading_error.csv",
       FileKind::kCsv,
       kNoFrame,
       "compared GPS interval: a yaw source's error against the GPS course",
       {Text("source"), Num("t_s", "s"), Num("error_deg", "deg")}},
      {"outage.csv",
       FileKind::kCsv,
       kNoFrame,
       "GPS-outage length: position error with GPS withheld",
       {Text("method"), Req("duration_s", "s"), Num("outages", "-"), Num("mean_error_m", "m"),
        Num("max_error_m", "m"), Num("mean_final_error_m", "m")}},
      {"holdout.csv",
       FileKind::kCsv,
       kUtmFrame,
       "held-out track at a withheld GPS fix (after the split), the fix and the distance to it",
       {Text("method"), Time(), Req("east_m", "m"), Req("north_m", "m"), Req("gps_east_m", "m"),
        Req("gps_north_m", "m"), Req("error_m", "m")}},
      {"comparison.csv",
       FileKind::kCsv,
       kNoFrame,
       "metric: closed form against optimised (and the VN-100 onboard estimate where it applies)",
       {Text("group"), Text("metric"), Text("unit"), Num("closed_form", "-"), Num("optimised", "-"),
        Num("onboard", "-"), Text("best"), Text("closed_form_estimate"),
        Text("optimised_estimate")}},
      Other("comparison.txt", FileKind::kText, "comparison.csv as aligned columns"),
      Other("comparison.md", FileKind::kText, "comparison.csv as a markdown table"),
      {"trajectories.geojson",
       FileKind::kGeoJson,
       "WGS84 longitude, latitude (RFC 7946)",
       "GPS, closed-form dead reckoning and joint smoother as LineStrings",
       {}},
      Other("calibration.cfg", FileKind::kText, "the calibrations, for --calibration-file"),
      Other("nav-run.txt", FileKind::kText, "marks a complete nav run folder"),
      Other("report.html", FileKind::kHtml, "nav run's report"),
  };
}

std::vector<FileSpec> AllFiles() {
  std::vector<FileSpec> all = ClosedFormFiles();
  for (const std::vector<FileSpec>& part : {OptimisedFiles(), RunFiles()}) {
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

}  // namespace

const std::vector<ColumnSpec>& NameValueColumns() {
  static const std::vector<ColumnSpec> columns = {Text("name"),         {"value", "-", T::kValue},
                                                  Text("unit"),         Num("sigma", "-"),
                                                  Num("ci95_low", "-"), Num("ci95_high", "-")};
  return columns;
}

const std::vector<FileSpec>& OutputFiles() {
  static const std::vector<FileSpec> files = AllFiles();
  return files;
}

const FileSpec* FindOutputFile(std::string_view name) {
  for (const FileSpec& spec : OutputFiles()) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

const FileSpec& OutputFile(std::string_view name) {
  const FileSpec* spec = FindOutputFile(name);
  if (spec == nullptr) {
    throw Error("no output file is defined as '" + std::string(name) +
                "' (nav/output/output_files.cc)");
  }
  return *spec;
}

}  // namespace nav::output
