// Every parameter of the simulator, with its unit and default (docs/simulator.md lists the same).
// All values are SI (m, s, rad, m/s^2, rad/s, tesla); noise is given as continuous-time densities
// and discretised at the sample rate f_s as sigma_discrete = density * sqrt(f_s).
// Defaults follow the VN-100 datasheet (accelerometer 0.14 mg/sqrt(Hz), gyroscope
// 0.0035 deg/s/sqrt(Hz), magnetometer 140 ugauss/sqrt(Hz)) and a BU-353S4-like GPS puck.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "nav/core/units.h"

namespace nav::sim {

// How the car drives a route (motion.h).
struct MotionConfig {
  double max_speed_mps = 13.0;          // speed cap on every segment without its own limit [m/s]
  double max_reverse_speed_mps = 1.5;   // speed cap while reversing [m/s]
  double max_accel_mps2 = 1.5;          // longitudinal acceleration limit [m/s^2]
  double max_brake_mps2 = 2.0;          // braking (deceleration) limit [m/s^2]
  double max_lateral_accel_mps2 = 2.0;  // lateral acceleration limit in turns: v <= sqrt(a/|k|)
  double driver_time_constant_s = 0.3;  // each of three cascaded first-order lags that smooth the
                                        // planned speed into the driven speed [s]
  double profile_step_m = 0.5;          // arc-length step of the speed planner [m]
  double command_step_s = 0.01;         // the planned speed is held constant over this step [s]
  // Road profiles, sums of sinusoids in travelled distance d: angle(d) = sum a_k sin(2 pi
  // d/L_k+p_k).
  double road_pitch_amplitude_rad = 0.0;   // grade amplitude of each of 2 terms (0 = flat) [rad]
  double road_pitch_wavelength_m = 400.0;  // wavelength of the first term (second: 0.37x) [m]
  double road_bank_amplitude_rad = 0.0;    // bank (cross slope) amplitude of each of 2 terms [rad]
  double road_bank_wavelength_m = 150.0;   // wavelength of the first term (second: 0.41x) [m]
};

// The IMU (imu_model.h). The sensor case is nominally aligned with the vehicle frame; the Drive
// stores what a loader would produce from a forward-mounted VN-100: the case's readings rotated
// FRD -> FLU, i.e. in the (slightly misaligned) case axes, SI units.
struct ImuConfig {
  double rate_hz = 40.0;                    // sample rate [Hz]
  double lever_arm_x_m = 0.3;               // x_c: IMU ahead of the rotation centre (rear axle) [m]
  double lever_arm_y_m = 0.0;               // IMU left of the centre line [m]
  double lever_arm_z_m = 0.0;               // IMU above the rotation centre [m]
  double mount_roll_rad = 0.5 * kDegToRad;  // case roll about vehicle x [rad]
  double mount_pitch_rad = -1.0 * kDegToRad;   // case pitch, nose up positive [rad]
  double mount_yaw_rad = 1.5 * kDegToRad;      // case yaw about vehicle z, left positive [rad]
  double gravity_mps2 = kStandardGravityMps2;  // local gravity [m/s^2]

  // White noise densities (VN-100 datasheet).
  double accel_noise_density = 0.14e-3 * kStandardGravityMps2;  // [m/s^2/sqrt(Hz)] (0.14 mg)
  double gyro_noise_density = 0.0035 * kDegToRad;               // [rad/s/sqrt(Hz)]
  // Turn-on biases, drawn once per axis from N(0, sigma^2).
  double accel_bias_sigma_mps2 = 0.03;  // [m/s^2]
  double gyro_bias_sigma_radps = 5e-4;  // [rad/s]
  // Bias random walk: b_{k+1} = b_k + q * sqrt(dt) * n, n ~ N(0, 1).
  double accel_bias_walk = 2e-5;  // q_a [m/s^2/sqrt(s)] = [m/s^3/sqrt(Hz)]
  double gyro_bias_walk = 2e-6;   // q_g [rad/s/sqrt(s)] = [rad/s^2/sqrt(Hz)]
  // Bias steps (e.g. after a temperature change): Poisson events, each adds N(0, sigma^2) per axis.
  double bias_step_rate_per_hour = 2.0;      // expected steps per hour [1/h] (0 = none)
  double accel_bias_step_sigma_mps2 = 0.01;  // [m/s^2]
  double gyro_bias_step_sigma_radps = 2e-4;  // [rad/s]
  // Scale-factor errors, drawn once per axis from N(0, sigma^2): reading = (1 + s) * true.
  double accel_scale_sigma = 2e-3;  // [-]
  double gyro_scale_sigma = 2e-3;   // [-]
  // A fixed gyro z scale-factor error added to the drawn one (MEMS gyros: 0.5-2 %) [-].
  double gyro_z_scale_offset = 0.0;
  // A MEMS gyro's in-run errors beyond the above (docs/simulator.md, "A realistic MEMS gyro"); all
  // off by default. Bias instability: a first-order Gauss-Markov bias per axis on top of the
  // turn-on bias, walk and steps, c_{k+1} = rho c_k + sigma sqrt(1 - rho^2) n, rho = exp(-dt/tau),
  // started from its stationary distribution.
  double gyro_bias_instability_radps = 0.0;   // stationary sigma of c [rad/s] (0 = none)
  double gyro_bias_instability_time_s = 300;  // its correlation time tau [s]
  // Scale-factor asymmetry of the z gyro: its scale is (1 + s + a) for positive (left) rates and
  // (1 + s - a) for negative ones, i.e. the reading gains a |w_z| [-].
  double gyro_z_scale_asymmetry = 0.0;
  // g-sensitivity of the z gyro to the case's horizontal specific force: it gains
  // k_x f_x + k_y f_y [rad/s per m/s^2] (in a turn f_y = v w: an error that follows the turns).
  Eigen::Vector2d gyro_z_g_sensitivity = Eigen::Vector2d::Zero();
  // Engine vibration while the engine runs: a sinusoid at the firing frequency plus white noise.
  double engine_start_s = 0.0;           // engine starts this long after the recording starts [s]
  double vibration_frequency_hz = 26.7;  // at idle (800 rpm 4-cylinder: 2 firings per rev) [Hz]
  double vibration_frequency_per_mps = 1.5;       // firing frequency rise with speed [Hz/(m/s)]
  double vibration_accel_amplitude_mps2 = 0.05;   // sinusoid amplitude on x, y; 2x on z [m/s^2]
  double vibration_accel_noise_mps2 = 0.02;       // extra white noise per sample [m/s^2]
  double vibration_gyro_amplitude_radps = 0.002;  // sinusoid amplitude on each gyro axis [rad/s]
  // The sensor's onboard attitude estimate: truth of the case + Gauss-Markov error + noise.
  double onboard_yaw_error_sigma_rad = 4.0 * kDegToRad;   // steady-state sigma of the yaw error
  double onboard_tilt_error_sigma_rad = 0.3 * kDegToRad;  // same for pitch and roll
  double onboard_error_time_s = 60.0;                     // correlation time of those errors [s]
  double onboard_noise_rad = 0.05 * kDegToRad;            // white noise per sample [rad]
  bool onboard_yaw_magnetic = true;  // yaw relative to magnetic north, as a VN-100 reports it
};

// The magnetometer (magnetometer_model.h); Earth's field defaults are Boston's.
struct MagnetometerConfig {
  double field_tesla = 52e-6;                  // magnitude of Earth's field [T]
  double inclination_rad = 66.0 * kDegToRad;   // dip below the horizontal, down positive [rad]
  double declination_rad = -14.0 * kDegToRad;  // magnetic north east of true north [rad]
  // Distortion in the stored (case FLU) axes: m = soft_iron * m_earth + hard_iron + noise.
  Eigen::Vector3d hard_iron_tesla = Eigen::Vector3d(9e-6, -14e-6, 6e-6);  // [T]
  Eigen::Matrix3d soft_iron = (Eigen::Matrix3d() << 1.06, 0.04, -0.02,    //
                               0.04, 0.93, 0.03,                          //
                               -0.02, 0.03, 1.01)
                                  .finished();          // symmetric [-]
  double noise_density_tesla = 140e-6 * kGaussToTesla;  // [T/sqrt(Hz)] (140 ugauss/sqrt(Hz))
  // Disturbances (passing vehicles, bridges): Poisson bursts with a raised-cosine envelope.
  double disturbance_rate_per_min = 0.3;  // expected bursts per minute [1/min] (0 = none)
  double disturbance_duration_s = 2.0;    // length of each burst [s]
  double disturbance_tesla = 5e-6;        // peak amplitude, random direction [T]
  // Local anomalies while driving (rails, bridges, parked cars, steel in buildings): Poisson
  // events that turn Earth's horizontal field about the vertical, so the magnetic heading is off
  // by e_j(t) = A_j (1 - cos(2 pi (t - t_j) / T_j)) / 2 over [t_j, t_j + T_j], T_j uniform in
  // [min, max] duration, |A_j| uniform in [min, max] angle with a random sign. Off by default.
  double anomaly_rate_per_min = 0.0;          // expected anomalies per minute [1/min] (0 = none)
  double anomaly_min_duration_s = 2.0;        // [s]
  double anomaly_max_duration_s = 20.0;       // [s]
  double anomaly_min_rad = 5.0 * kDegToRad;   // peak heading error, smallest [rad]
  double anomaly_max_rad = 15.0 * kDegToRad;  // largest [rad]
  // The car's own field during this recording beyond hard_iron_tesla (e.g. the drive's load or
  // electrics differ from the circles recording's): added to the hard iron [T] (case FLU axes).
  Eigen::Vector3d extra_hard_iron_tesla = Eigen::Vector3d::Zero();
};

// A fixed GPS outage.
struct GpsOutage {
  double start_s = 0.0;     // from the start of the recording [s]
  double duration_s = 0.0;  // [s]
};

// The GPS receiver (gps_model.h).
struct GpsConfig {
  double rate_hz = 1.0;               // fix rate [Hz]
  double latency_s = 0.1;             // a fix stamped t reports the position at t - latency [s]
  double hdop = 1.2;                  // mean HDOP [-]
  double hdop_wander = 0.2;           // sigma of the slow HDOP variation (tau 300 s) [-]
  double white_sigma_m = 0.4;         // horizontal white error per axis at HDOP 1 [m]
  double bias_sigma_m = 2.0;          // steady-state sigma of the Gauss-Markov bias per axis [m]
  double bias_time_s = 120.0;         // correlation time of that bias [s]
  double vertical_factor = 1.8;       // vertical errors are this many times the horizontal [-]
  double outlier_probability = 0.01;  // chance that a fix is a multipath outlier [-]
  double outlier_sigma_m = 15.0;      // sigma per horizontal axis of an outlier's jump [m]
  double dropout_probability = 0.01;  // chance that a single fix is missing [-]
  double outage_rate_per_hour = 0.0;  // random outages per hour [1/h]
  double outage_duration_s = 20.0;    // length of each random outage [s]
  std::vector<GpsOutage> outages;     // fixed outages
  int fix_quality = 2;                // GGA quality reported (2 = DGPS/SBAS like the real logs)
  double origin_latitude_deg = 42.336946;    // ENU origin: Ruggles car park, Boston [deg]
  double origin_longitude_deg = -71.089605;  // [deg]
  double origin_altitude_m = 13.9;           // origin altitude (used as the GGA altitude) [m]
};

struct SimulationConfig {
  std::uint64_t seed = 1;                 // every random stream is derived from this
  double start_time_unix_s = 1710601200;  // first sample's time: 2024-03-16 15:00:00 UTC [s]
  double duration_s = 0.0;                // 0: the route's length; else truncate or park [s]
  double lead_in_s = 10.0;                // parked with the engine on before driving [s]
  double lead_out_s = 10.0;               // parked after the route [s]
  // Also keep $VNYMR / $GPGGA text per sample in the Drive. Off by default: the writers format the
  // same sentences from the samples (nav/io/assembly/drive_tables.h), and formatting costs ~2 us a
  // sample.
  bool raw_sentences = false;
  MotionConfig motion;
  ImuConfig imu;
  MagnetometerConfig mag;
  GpsConfig gps;
  // Error switches (tests): imu_errors = false makes the IMU ideal (no noise, bias, scale error or
  // vibration; lever arm and mounting angles stay), mag_noise = false removes the magnetometer's
  // noise and disturbances (hard and soft iron stay), gps_errors = false makes every fix exact
  // (latency stays) and removes dropouts and random outages.
  bool imu_errors = true;
  bool mag_noise = true;
  bool gps_errors = true;
};

// The drive-time realism of the GPS-free tests and results (docs/simulator.md, "Drive
// realism"; the same by nav simulate's options there): local magnetic anomalies, 16 a minute,
// 2-8 s, 5-15 deg (overlapping: about 7 deg RMS, correlated over seconds like a real city drive's);
// an extra hard iron of 2 % of the field (in the case's x/y plane), a car field other than the
// circles recording's; a realistic MEMS gyro: z scale-factor error +1.5 %, z scale asymmetry
// 0.5 %, a Gauss-Markov bias instability of 10 deg/h (300 s), a z g-sensitivity of 0.05 deg/s/g
// to the lateral specific force.
inline SimulationConfig WithDriveRealism(SimulationConfig config) {
  config.mag.anomaly_rate_per_min = 16.0;
  config.mag.anomaly_min_duration_s = 2.0;
  config.mag.anomaly_max_duration_s = 8.0;
  config.mag.anomaly_min_rad = 5.0 * kDegToRad;
  config.mag.anomaly_max_rad = 15.0 * kDegToRad;
  config.mag.extra_hard_iron_tesla =
      0.02 * config.mag.field_tesla * Eigen::Vector3d(0.6, -0.8, 0.0);
  config.imu.gyro_z_scale_offset = 0.015;
  config.imu.gyro_z_scale_asymmetry = 0.005;
  config.imu.gyro_bias_instability_radps = 10.0 * kDegToRad / 3600.0;
  config.imu.gyro_bias_instability_time_s = 300.0;
  config.imu.gyro_z_g_sensitivity = Eigen::Vector2d(0.0, 0.05 * kDegToRad / kStandardGravityMps2);
  return config;
}

}  // namespace nav::sim
