// nav simulate: a drive with known ground truth (docs/simulator.md).
//   nav simulate --donuts --out DIR [--format bag]
//   nav simulate --route route.txt --duration 900 --seed 7 --out DIR
//   nav simulate --route-from-gps drive.bag --out DIR
// Writes DIR/NAME.<format> (the drive as the readers read it), DIR/NAME.truth.csv (per IMU
// sample truth and the constants), DIR/NAME.truth.tum (trajectory) and DIR/NAME.truth_gps.csv.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "command.h"
#include "nav/core/error.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/load.h"
#include "nav/sim/drive_files.h"
#include "nav/sim/quirks.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/sim/truth_io.h"

namespace nav::cli {
namespace {

// Parses "a,b,c" (spaces allowed) into exactly `count` numbers.
std::vector<double> ParseList(const std::string& text, std::size_t count, const std::string& what) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    while (end && *end == ' ') ++end;
    if (item.empty() || !end || *end != '\0' || !std::isfinite(value)) {
      throw Error(what + ": '" + item + "' is not a number");
    }
    values.push_back(value);
  }
  if (values.size() != count) {
    throw Error(what + ": expected " + std::to_string(count) + " comma-separated numbers, got '" +
                text + "'");
  }
  return values;
}

// Values in the units the options use (deg, uT, mg, ...), converted into the config afterwards.
struct UserUnits {
  double mount_roll_deg, mount_pitch_deg, mount_yaw_deg;
  double accel_density_ug, gyro_density_dps;
  double onboard_yaw_deg, onboard_tilt_deg, onboard_noise_deg;
  double field_ut, inclination_deg, declination_deg, mag_density_ugauss, disturbance_ut;
  double road_pitch_deg, road_bank_deg;
  double anomaly_min_deg, anomaly_max_deg;
  double gyro_instability_dph;
  std::string gyro_z_g_sensitivity_dpsg = "0,0";
  std::string hard_iron_ut = "9,-14,6";
  std::string extra_hard_iron_ut = "0,0,0";
  std::string soft_iron = "1.06,0.93,1.01,0.04,-0.02,0.03";
  std::vector<std::string> outages;
  std::uint64_t seed = 1;
};

// A double option of one group: its name, where it goes, its default and its help.
struct DoubleOption {
  const char* name;
  double* target;
  double default_value;
  const char* help;
};

void AddDoubles(po::options_description& group, const std::vector<DoubleOption>& options) {
  for (const DoubleOption& o : options) {
    group.add_options()(o.name, DoubleValue(o.target, o.default_value), o.help);
  }
}

// The recording: seed, start time, length and the parked lead-in and lead-out.
po::options_description RecordingOptions(sim::SimulationConfig& c, UserUnits& u,
                                         const sim::SimulationConfig& d) {
  po::options_description general("Recording");
  general.add_options()("seed", po::value<std::uint64_t>(&u.seed)->default_value(1),
                        "random seed; every noise stream derives from it [-]")(
      "start-time",
      po::value<double>(&c.start_time_unix_s)->default_value(d.start_time_unix_s, "1710601200"),
      "time of the first sample, Unix time (default 2024-03-16 15:00:00 UTC) [s]");
  AddDoubles(general, {
                          {"duration", &c.duration_s, 0.0,
                           "recording length; 0 = the route's own length, shorter truncates, "
                           "longer parks at the end [s]"},
                          {"lead-in", &c.lead_in_s, d.lead_in_s,
                           "parked, engine running, before driving [s]"},
                          {"lead-out", &c.lead_out_s, d.lead_out_s, "parked after the route [s]"},
                      });
  return general;
}

// The driver and the road: speed and acceleration limits, grade and bank.
po::options_description MotionOptions(sim::SimulationConfig& c, UserUnits& u,
                                      const sim::SimulationConfig& d) {
  po::options_description motion("Motion");
  AddDoubles(
      motion,
      {
          {"max-speed", &c.motion.max_speed_mps, d.motion.max_speed_mps,
           "speed cap where the route sets none [m/s]"},
          {"max-reverse-speed", &c.motion.max_reverse_speed_mps, d.motion.max_reverse_speed_mps,
           "speed cap while reversing [m/s]"},
          {"max-accel", &c.motion.max_accel_mps2, d.motion.max_accel_mps2,
           "acceleration limit [m/s^2]"},
          {"max-brake", &c.motion.max_brake_mps2, d.motion.max_brake_mps2, "braking limit [m/s^2]"},
          {"max-lateral-accel", &c.motion.max_lateral_accel_mps2, d.motion.max_lateral_accel_mps2,
           "lateral acceleration limit in turns, v <= sqrt(a / |curvature|) [m/s^2]"},
          {"driver-time-constant", &c.motion.driver_time_constant_s,
           d.motion.driver_time_constant_s,
           "time constant of each of the three lags smoothing the planned speed [s]"},
          {"road-pitch-amplitude-deg", &u.road_pitch_deg, 0.0,
           "amplitude of each of the two sinusoids of road grade (0 = flat) [deg]"},
          {"road-pitch-wavelength", &c.motion.road_pitch_wavelength_m,
           d.motion.road_pitch_wavelength_m,
           "wavelength of the first grade sinusoid (the second: 0.37x) [m]"},
          {"road-bank-amplitude-deg", &u.road_bank_deg, 0.0,
           "amplitude of each of the two sinusoids of road bank [deg]"},
          {"road-bank-wavelength", &c.motion.road_bank_wavelength_m,
           d.motion.road_bank_wavelength_m,
           "wavelength of the first bank sinusoid (the second: 0.41x) [m]"},
      });
  return motion;
}

// The IMU: rate, lever arm, mounting, noise, biases, scale factors, vibration, onboard angles.
po::options_description ImuOptions(sim::SimulationConfig& c, UserUnits& u,
                                   const sim::SimulationConfig& d) {
  const sim::ImuConfig& di = d.imu;
  po::options_description imu("IMU (VN-100-like)");
  imu.add_options()("gyro-z-g-sensitivity-dpsg",
                    po::value<std::string>(&u.gyro_z_g_sensitivity_dpsg)
                        ->default_value(u.gyro_z_g_sensitivity_dpsg),
                    "gyro z error per g of the case's specific force along x,y (0,0 = none) "
                    "[deg/s/g]");
  AddDoubles(
      imu,
      {
          {"imu-rate", &c.imu.rate_hz, di.rate_hz, "sample rate [Hz]"},
          {"lever-arm-x", &c.imu.lever_arm_x_m, di.lever_arm_x_m,
           "x_c: IMU ahead of the rotation centre (rear axle) [m]"},
          {"lever-arm-y", &c.imu.lever_arm_y_m, di.lever_arm_y_m,
           "IMU left of the centre line [m]"},
          {"lever-arm-z", &c.imu.lever_arm_z_m, di.lever_arm_z_m,
           "IMU above the rotation centre [m]"},
          {"mount-roll-deg", &u.mount_roll_deg, 0.5,
           "sensor case roll about vehicle x, right side down [deg]"},
          {"mount-pitch-deg", &u.mount_pitch_deg, -1.0, "sensor case pitch, nose up [deg]"},
          {"mount-yaw-deg", &u.mount_yaw_deg, 1.5, "sensor case yaw about vehicle z, left [deg]"},
          {"gravity", &c.imu.gravity_mps2, di.gravity_mps2, "local gravity [m/s^2]"},
          {"accel-noise-density-ug", &u.accel_density_ug, 140.0,
           "accelerometer white noise density (VN-100: 0.14 mg/sqrt(Hz)) [ug/sqrt(Hz)]"},
          {"gyro-noise-density-dps", &u.gyro_density_dps, 0.0035,
           "gyroscope white noise density (VN-100) [deg/s/sqrt(Hz)]"},
          {"accel-bias-sigma", &c.imu.accel_bias_sigma_mps2, di.accel_bias_sigma_mps2,
           "turn-on accelerometer bias, per axis [m/s^2]"},
          {"gyro-bias-sigma", &c.imu.gyro_bias_sigma_radps, di.gyro_bias_sigma_radps,
           "turn-on gyroscope bias, per axis [rad/s]"},
          {"accel-bias-walk", &c.imu.accel_bias_walk, di.accel_bias_walk,
           "accelerometer bias random walk [m/s^2/sqrt(s)]"},
          {"gyro-bias-walk", &c.imu.gyro_bias_walk, di.gyro_bias_walk,
           "gyroscope bias random walk [rad/s/sqrt(s)]"},
          {"bias-step-rate", &c.imu.bias_step_rate_per_hour, di.bias_step_rate_per_hour,
           "expected bias steps (temperature changes) per hour [1/h]"},
          {"accel-bias-step", &c.imu.accel_bias_step_sigma_mps2, di.accel_bias_step_sigma_mps2,
           "sigma of an accelerometer bias step [m/s^2]"},
          {"gyro-bias-step", &c.imu.gyro_bias_step_sigma_radps, di.gyro_bias_step_sigma_radps,
           "sigma of a gyroscope bias step [rad/s]"},
          {"accel-scale-sigma", &c.imu.accel_scale_sigma, di.accel_scale_sigma,
           "accelerometer scale-factor error, per axis [-]"},
          {"gyro-scale-sigma", &c.imu.gyro_scale_sigma, di.gyro_scale_sigma,
           "gyroscope scale-factor error, per axis [-]"},
          {"gyro-z-scale-offset", &c.imu.gyro_z_scale_offset, di.gyro_z_scale_offset,
           "fixed gyro z scale-factor error added to the drawn one (MEMS: 0.005-0.02) [-]"},
          {"gyro-bias-instability-dph", &u.gyro_instability_dph, 0.0,
           "stationary sigma of a Gauss-Markov gyro bias, per axis (0 = none) [deg/h]"},
          {"gyro-bias-instability-time", &c.imu.gyro_bias_instability_time_s,
           di.gyro_bias_instability_time_s, "correlation time of that bias [s]"},
          {"gyro-z-scale-asymmetry", &c.imu.gyro_z_scale_asymmetry, di.gyro_z_scale_asymmetry,
           "gyro z scale (1 + s + a) for left turns, (1 + s - a) for right turns [-]"},
          {"engine-start", &c.imu.engine_start_s, di.engine_start_s,
           "engine vibration starts this long after the recording starts [s]"},
          {"vibration-frequency", &c.imu.vibration_frequency_hz, di.vibration_frequency_hz,
           "engine firing frequency at idle [Hz]"},
          {"vibration-frequency-per-speed", &c.imu.vibration_frequency_per_mps,
           di.vibration_frequency_per_mps, "rise of the firing frequency with speed [Hz/(m/s)]"},
          {"vibration-accel", &c.imu.vibration_accel_amplitude_mps2,
           di.vibration_accel_amplitude_mps2,
           "vibration sinusoid amplitude on accel x, y (z: twice) [m/s^2]"},
          {"vibration-accel-noise", &c.imu.vibration_accel_noise_mps2,
           di.vibration_accel_noise_mps2,
           "broadband vibration noise per accelerometer sample [m/s^2]"},
          {"vibration-gyro", &c.imu.vibration_gyro_amplitude_radps,
           di.vibration_gyro_amplitude_radps,
           "vibration sinusoid amplitude on each gyro axis [rad/s]"},
          {"onboard-yaw-error-deg", &u.onboard_yaw_deg, 4.0,
           "sigma of the onboard yaw estimate's wandering error [deg]"},
          {"onboard-tilt-error-deg", &u.onboard_tilt_deg, 0.3,
           "sigma of the onboard pitch/roll wandering error [deg]"},
          {"onboard-error-time", &c.imu.onboard_error_time_s, di.onboard_error_time_s,
           "correlation time of the onboard attitude errors [s]"},
          {"onboard-noise-deg", &u.onboard_noise_deg, 0.05,
           "white noise of the onboard angles [deg]"},
      });
  return imu;
}

// The magnetometer and the field: hard and soft iron, noise, disturbance bursts, anomalies.
po::options_description MagnetometerOptions(sim::SimulationConfig& c, UserUnits& u,
                                            const sim::SimulationConfig& d) {
  const sim::MagnetometerConfig& dm = d.mag;
  po::options_description mag("Magnetometer");
  mag.add_options()("hard-iron-ut",
                    po::value<std::string>(&u.hard_iron_ut)->default_value(u.hard_iron_ut),
                    "hard-iron offset x,y,z in the stored (FLU) axes [uT]")(
      "soft-iron", po::value<std::string>(&u.soft_iron)->default_value(u.soft_iron),
      "symmetric soft-iron matrix xx,yy,zz,xy,xz,yz [-]")(
      "extra-hard-iron-ut",
      po::value<std::string>(&u.extra_hard_iron_ut)->default_value(u.extra_hard_iron_ut),
      "hard iron of this recording beyond --hard-iron-ut (a car field other than the circles') "
      "x,y,z [uT]");
  AddDoubles(
      mag,
      {
          {"field-ut", &u.field_ut, 52.0, "Earth's field magnitude (Boston) [uT]"},
          {"inclination-deg", &u.inclination_deg, 66.0, "field inclination, down positive [deg]"},
          {"declination-deg", &u.declination_deg, -14.0, "magnetic north east of true north [deg]"},
          {"mag-noise-density-ugauss", &u.mag_density_ugauss, 140.0,
           "magnetometer white noise density (VN-100) [ugauss/sqrt(Hz)]"},
          {"disturbance-rate", &c.mag.disturbance_rate_per_min, dm.disturbance_rate_per_min,
           "expected magnetic disturbance bursts per minute [1/min]"},
          {"disturbance-duration", &c.mag.disturbance_duration_s, dm.disturbance_duration_s,
           "length of a burst [s]"},
          {"disturbance-ut", &u.disturbance_ut, 5.0, "peak amplitude of a burst [uT]"},
          {"anomaly-rate", &c.mag.anomaly_rate_per_min, dm.anomaly_rate_per_min,
           "expected local magnetic anomalies (heading errors) per minute [1/min]"},
          {"anomaly-min-duration", &c.mag.anomaly_min_duration_s, dm.anomaly_min_duration_s,
           "shortest anomaly [s]"},
          {"anomaly-max-duration", &c.mag.anomaly_max_duration_s, dm.anomaly_max_duration_s,
           "longest anomaly [s]"},
          {"anomaly-min-deg", &u.anomaly_min_deg, 5.0, "smallest peak heading error [deg]"},
          {"anomaly-max-deg", &u.anomaly_max_deg, 15.0, "largest peak heading error [deg]"},
      });
  return mag;
}

// The GPS: rate, latency, HDOP, errors, outliers, dropouts, outages and the ENU origin.
po::options_description GpsOptions(sim::SimulationConfig& c, UserUnits& u,
                                   const sim::SimulationConfig& d) {
  const sim::GpsConfig& dg = d.gps;
  po::options_description gps("GPS");
  gps.add_options()("gps-outage", po::value<std::vector<std::string>>(&u.outages)->composing(),
                    "an outage START:DURATION from the recording start, repeatable [s:s]")(
      "fix-quality", po::value<int>(&c.gps.fix_quality)->default_value(dg.fix_quality),
      "GGA fix quality reported (1 GPS, 2 DGPS) [-]");
  AddDoubles(gps, {
                      {"gps-rate", &c.gps.rate_hz, dg.rate_hz, "fix rate [Hz]"},
                      {"gps-latency", &c.gps.latency_s, dg.latency_s,
                       "a fix stamped t reports the position at t - latency [s]"},
                      {"hdop", &c.gps.hdop, dg.hdop, "mean HDOP [-]"},
                      {"hdop-wander", &c.gps.hdop_wander, dg.hdop_wander,
                       "sigma of the slow HDOP variation [-]"},
                      {"gps-white-sigma", &c.gps.white_sigma_m, dg.white_sigma_m,
                       "white position error per horizontal axis at HDOP 1 [m]"},
                      {"gps-bias-sigma", &c.gps.bias_sigma_m, dg.bias_sigma_m,
                       "steady-state sigma of the wandering bias per axis [m]"},
                      {"gps-bias-time", &c.gps.bias_time_s, dg.bias_time_s,
                       "correlation time of the bias [s]"},
                      {"gps-vertical-factor", &c.gps.vertical_factor, dg.vertical_factor,
                       "vertical errors relative to horizontal [-]"},
                      {"gps-outlier-probability", &c.gps.outlier_probability,
                       dg.outlier_probability, "chance that a fix is a multipath outlier [-]"},
                      {"gps-outlier-sigma", &c.gps.outlier_sigma_m, dg.outlier_sigma_m,
                       "sigma of an outlier's jump per horizontal axis [m]"},
                      {"gps-dropout-probability", &c.gps.dropout_probability,
                       dg.dropout_probability, "chance that a fix is missing [-]"},
                      {"gps-outage-rate", &c.gps.outage_rate_per_hour, dg.outage_rate_per_hour,
                       "random outages per hour [1/h]"},
                      {"gps-outage-duration", &c.gps.outage_duration_s, dg.outage_duration_s,
                       "length of a random outage [s]"},
                      {"origin-lat", &c.gps.origin_latitude_deg, dg.origin_latitude_deg,
                       "latitude of the ENU origin, where the route starts [deg]"},
                      {"origin-lon", &c.gps.origin_longitude_deg, dg.origin_longitude_deg,
                       "longitude of the ENU origin [deg]"},
                      {"origin-alt", &c.gps.origin_altitude_m, dg.origin_altitude_m,
                       "altitude of the ENU origin [m]"},
                  });
  return gps;
}

// The route made from a recorded GPS track (--route-from-gps).
po::options_description RouteTrackOptions(sim::TrackOptions& track) {
  po::options_description route_track("Route from a GPS track (--route-from-gps)");
  AddDoubles(route_track, {
                              {"track-step", &track.resample_step_m, track.resample_step_m,
                               "arc-length resampling step [m]"},
                              {"track-smoothing", &track.smoothing_sigma_m, track.smoothing_sigma_m,
                               "Gaussian smoothing sigma along the path [m]"},
                              {"track-min-radius", &track.min_radius_m, track.min_radius_m,
                               "smallest turn radius kept [m]"},
                              {"track-stop-speed", &track.stop_speed_mps, track.stop_speed_mps,
                               "slower than this counts as stopped [m/s]"},
                              {"track-min-stop", &track.min_stop_s, track.min_stop_s,
                               "shorter stops are driven through [s]"},
                          });
  return route_track;
}

void AddOptions(po::options_description& all, sim::SimulationConfig& c, UserUnits& u,
                sim::TrackOptions& track) {
  const sim::SimulationConfig d;  // defaults
  all.add(RecordingOptions(c, u, d))
      .add(MotionOptions(c, u, d))
      .add(ImuOptions(c, u, d))
      .add(MagnetometerOptions(c, u, d))
      .add(GpsOptions(c, u, d))
      .add(RouteTrackOptions(track));
}

void FinishConfig(const UserUnits& u, sim::SimulationConfig& c) {
  c.seed = u.seed;
  c.imu.mount_roll_rad = u.mount_roll_deg * kDegToRad;
  c.imu.mount_pitch_rad = u.mount_pitch_deg * kDegToRad;
  c.imu.mount_yaw_rad = u.mount_yaw_deg * kDegToRad;
  c.imu.accel_noise_density = u.accel_density_ug * 1e-6 * kStandardGravityMps2;
  c.imu.gyro_noise_density = u.gyro_density_dps * kDegToRad;
  c.imu.onboard_yaw_error_sigma_rad = u.onboard_yaw_deg * kDegToRad;
  c.imu.onboard_tilt_error_sigma_rad = u.onboard_tilt_deg * kDegToRad;
  c.imu.onboard_noise_rad = u.onboard_noise_deg * kDegToRad;
  c.mag.field_tesla = u.field_ut * kMicroteslaToTesla;
  c.mag.inclination_rad = u.inclination_deg * kDegToRad;
  c.mag.declination_rad = u.declination_deg * kDegToRad;
  c.mag.noise_density_tesla = u.mag_density_ugauss * 1e-6 * kGaussToTesla;
  c.mag.disturbance_tesla = u.disturbance_ut * kMicroteslaToTesla;
  c.mag.anomaly_min_rad = u.anomaly_min_deg * kDegToRad;
  c.mag.anomaly_max_rad = u.anomaly_max_deg * kDegToRad;
  c.motion.road_pitch_amplitude_rad = u.road_pitch_deg * kDegToRad;
  c.motion.road_bank_amplitude_rad = u.road_bank_deg * kDegToRad;
  const std::vector<double> h = ParseList(u.hard_iron_ut, 3, "--hard-iron-ut");
  c.mag.hard_iron_tesla = Eigen::Vector3d(h[0], h[1], h[2]) * kMicroteslaToTesla;
  c.imu.gyro_bias_instability_radps = u.gyro_instability_dph * kDegToRad / 3600.0;
  const std::vector<double> g =
      ParseList(u.gyro_z_g_sensitivity_dpsg, 2, "--gyro-z-g-sensitivity-dpsg");
  c.imu.gyro_z_g_sensitivity = Eigen::Vector2d(g[0], g[1]) * kDegToRad / kStandardGravityMps2;
  const std::vector<double> x = ParseList(u.extra_hard_iron_ut, 3, "--extra-hard-iron-ut");
  c.mag.extra_hard_iron_tesla = Eigen::Vector3d(x[0], x[1], x[2]) * kMicroteslaToTesla;
  const std::vector<double> w = ParseList(u.soft_iron, 6, "--soft-iron");
  c.mag.soft_iron << w[0], w[3], w[4], w[3], w[1], w[5], w[4], w[5], w[2];
  for (const std::string& outage : u.outages) {
    const std::size_t colon = outage.find(':');
    if (colon == std::string::npos) {
      throw Error("--gps-outage: expected START:DURATION in seconds, got '" + outage + "'");
    }
    const std::vector<double> start = ParseList(outage.substr(0, colon), 1, "--gps-outage start");
    const std::vector<double> length =
        ParseList(outage.substr(colon + 1), 1, "--gps-outage duration");
    c.gps.outages.push_back({start[0], length[0]});
  }
}

// The GPS track of any log LoadDrive reads, as ENU metres about its first fix; the simulation's
// origin moves there too.
sim::Route RouteFromLog(const std::vector<std::string>& paths, const LoadOptions& load,
                        sim::TrackOptions track, sim::SimulationConfig& config) {
  const Drive drive = LoadDrive(paths, load);
  if (drive.gps.empty()) throw Error(paths.front() + ": the log has no GPS fixes to follow");
  const GpsFix& first = drive.gps.fixes.front();
  config.gps.origin_latitude_deg = first.latitude_deg;
  config.gps.origin_longitude_deg = first.longitude_deg;
  config.gps.origin_altitude_m = std::isfinite(first.altitude_m) ? first.altitude_m : 0.0;
  const LocalEnu enu(first.latitude_deg, first.longitude_deg, config.gps.origin_altitude_m);
  std::vector<Eigen::Vector2d> positions;
  std::vector<double> times;
  for (const GpsFix& fix : drive.gps.fixes) {
    positions.push_back(enu.Forward(fix.latitude_deg, fix.longitude_deg).head<2>());
    times.push_back(NanosToSeconds(fix.time_ns - first.time_ns));
  }
  track.max_speed_mps = config.motion.max_speed_mps;
  return sim::RouteFromTrack(positions, times, track);
}

// The --quirk help: every quirk with what real logs did.
std::string QuirkHelp() {
  std::string help =
      "a quirk of real recordings to reproduce, repeatable (docs/loading.md, \"Real-log "
      "quirks\"):";
  for (const sim::QuirkInfo& q : sim::Quirks()) {
    help += std::string("\n  ") + q.name + ": " + q.what + (q.csv_only ? " (csv)" : "");
  }
  return help;
}

}  // namespace

int RunSimulate(const std::vector<std::string>& args) {
  sim::SimulationConfig config;
  UserUnits units;
  sim::TrackOptions track;
  std::string route_file;
  std::vector<std::string> gps_logs;
  bool donuts = false;
  int donut_circles = 5;
  double donut_radius = 7.0;
  double donut_speed = 2.5;
  sim::DriveFileOptions output;
  std::size_t truth_every = 1;
  LoadOptions load;

  po::options_description options("Route and output");
  options.add_options()("route", po::value<std::string>(&route_file),
                        "route file of segments (docs/simulator.md: straight, turn, stop, uturn, "
                        "reverse, roundabout, circles, speed, laps)")(
      "route-from-gps", po::value<std::vector<std::string>>(&gps_logs)->multitoken(),
      "follow the GPS track of a log (any file LoadDrive reads), smoothed into a drivable path")(
      "donuts", po::bool_switch(&donuts), "drive donuts at a car park (calibration recording)")(
      "donut-circles", po::value<int>(&donut_circles)->default_value(5), "number of circles [-]")(
      "donut-radius", DoubleValue(&donut_radius, 7.0), "circle radius [m]")(
      "donut-speed", DoubleValue(&donut_speed, 2.5), "speed on the circles [m/s]")(
      "format", po::value<std::string>(&output.format)->default_value("bag"),
      "drive file format: bag (ROS1), csv (bagpy-style NAME.imu.csv + NAME.gps.csv), db3 "
      "(rosbag2 folder NAME/), mcap")(
      "truth-every", po::value<std::size_t>(&truth_every)->default_value(1),
      "write the truth of every N-th IMU sample only (NAME.truth.csv / .tum) [-]")(
      "bag-compression", po::value<std::string>(&output.bag_compression)->default_value("bz2"),
      "ROS1 bag chunk compression: none, bz2, lz4")(
      "mag-unit", po::value<std::string>(&output.mag_unit)->default_value("gauss"),
      "magnetometer unit in the drive file: gauss (like the real lab logs) or tesla")(
      "quirk", po::value<std::vector<std::string>>(&output.quirks)->composing(),
      QuirkHelp().c_str())("out", po::value<std::string>(&output.directory)->required(),
                           "output folder (created if absent)")(
      "name", po::value<std::string>(&output.name)->default_value("drive"),
      "base name of the files: NAME.<format>, NAME.truth.csv, NAME.truth.tum, "
      "NAME.truth_gps.csv");
  AddOptions(options, config, units, track);
  // The loading options that matter for reading a GPS track, as LoadOptionsDescription defines
  // them (its --mag-unit would clash with the output's --mag-unit; the IMU of that log is not
  // used).
  std::string mounting;
  const po::options_description every_loading_option = LoadOptionsDescription(load, mounting);
  po::options_description loading("Loading the --route-from-gps log");
  for (const std::string name : {"msg-path", "column-map", "gps-topic", "gps-clock"}) {
    for (const auto& option : every_loading_option.options()) {
      if (option->long_name() == name) loading.add(option);
    }
  }
  options.add(loading);
  po::variables_map values;
  if (!ParseCommandLine("simulate", "(--route FILE | --route-from-gps LOG... | --donuts) --out DIR",
                        args, options, {}, values)) {
    return 0;
  }
  FinishConfig(units, config);
  const int sources = (route_file.empty() ? 0 : 1) + (gps_logs.empty() ? 0 : 1) + (donuts ? 1 : 0);
  if (sources != 1) {
    throw po::error("give exactly one of --route, --route-from-gps and --donuts");
  }
  sim::CheckDriveFileOptions(output);
  sim::Route route;
  if (!route_file.empty()) {
    route = sim::ReadRouteFile(route_file, config.motion.max_speed_mps);
  } else if (!gps_logs.empty()) {
    route = RouteFromLog(gps_logs, load, track, config);
  } else {
    route = sim::DonutsRoute(donut_circles, donut_radius, donut_speed);
  }
  const sim::SimulatedDrive sim = sim::SimulateWithQuirks(config, route, output.quirks);
  const std::vector<std::string> written = sim::WriteDriveFiles(sim.drive, output);
  const std::string base = (std::filesystem::path(output.directory) / output.name).string();
  sim::WriteTruthCsv(base + ".truth.csv", sim.truth, truth_every);
  sim::WriteTruthTum(base + ".truth.tum", sim.truth, truth_every);
  sim::WriteGpsTruthCsv(base + ".truth_gps.csv", sim.truth);
  const double duration =
      NanosToSeconds(sim.drive.imu.samples.back().time_ns - sim.drive.imu.samples.front().time_ns);
  std::cout << "simulated " << duration << " s: " << sim.drive.imu.size() << " IMU samples, "
            << sim.drive.gps.size() << " GPS fixes, route " << route.total_length_m() << " m\n";
  for (const std::string& file : written) std::cout << "  " << file << "\n";
  std::cout << "  " << base << ".truth.csv\n  " << base << ".truth.tum\n  " << base
            << ".truth_gps.csv\n";
  return 0;
}

}  // namespace nav::cli
