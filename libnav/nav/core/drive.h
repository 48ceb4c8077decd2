// The data model every stage consumes: a Drive is an IMU series, a GPS series and what the
// loader learned about them. No stage after loading knows which file format it came from.
//
// Units and frames (nav/core/frames.h): times are int64 ns since the Unix epoch; IMU vectors are
// in the vehicle frame (x forward, y left, z up) in SI units (m/s^2, rad/s, tesla).
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/core/error.h"
#include "nav/core/frames.h"
#include "nav/core/time.h"

namespace nav {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The VN-100's own attitude estimate, converted from its NED Euler angles.
struct OnboardAttitude {
  double yaw_enu_rad = kNaN;  // from the compass heading: pi/2 - heading
  double pitch_rad = kNaN;    // nose up positive (as the VN-100 reports)
  double roll_rad = kNaN;     // right side down positive (as the VN-100 reports)
};

struct ImuSample {
  TimeNs time_ns = 0;
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Constant(kNaN);  // specific force, vehicle frame
  Eigen::Vector3d gyro_radps = Eigen::Vector3d::Constant(kNaN);  // angular rate, vehicle frame
  Eigen::Vector3d mag_tesla = Eigen::Vector3d::Constant(kNaN);   // magnetic field, vehicle frame
  OnboardAttitude onboard;                                       // NaN where the log has none
  bool has_mag() const { return mag_tesla.allFinite(); }
  bool has_onboard() const { return std::isfinite(onboard.yaw_enu_rad); }
};

struct GpsFix {
  TimeNs time_ns = 0;
  double latitude_deg = kNaN;
  double longitude_deg = kNaN;
  double altitude_m = kNaN;
  double hdop = kNaN;    // NaN when unknown
  int fix_quality = -1;  // GGA quality (0 invalid, 1 GPS, 2 DGPS, 4 RTK, ...), -1 unknown
  int satellites = -1;   // -1 unknown
  // UTM, always computed from latitude/longitude with GeographicLib (never trusted from the log).
  double utm_easting_m = kNaN;
  double utm_northing_m = kNaN;
  int utm_zone = 0;
  bool utm_northern = true;
};

struct ImuSeries {
  std::vector<ImuSample> samples;
  std::vector<std::string> raw_sentences;  // parallel to samples when the log kept them, else empty
  std::size_t size() const { return samples.size(); }
  bool empty() const { return samples.empty(); }
};

struct GpsSeries {
  std::vector<GpsFix> fixes;
  std::vector<std::string> raw_sentences;  // parallel to fixes when the log kept them, else empty
  std::size_t size() const { return fixes.size(); }
  bool empty() const { return fixes.empty(); }
};

// A loader's remark about the data: `code` is stable for machines (e.g. "mag-unit-gauss",
// "imu-low-rate"), `message` says to a person what was found and what was done.
struct Warning {
  std::string code;
  std::string message;
};

struct Gap {
  TimeNs start_ns = 0;  // time of the last sample before the gap
  TimeNs end_ns = 0;    // time of the first sample after it
  double duration_s() const { return NanosToSeconds(end_ns - start_ns); }
};

// What was learned about one stream (IMU or GPS) while loading it.
struct StreamInfo {
  std::vector<std::string> source_files;
  std::string topic;         // topic, CSV file or sentence type it came from
  std::string message_type;  // e.g. "sensor_msgs/Imu", "lab4_driver/Vectornav", "$VNYMR"
  std::string clock;         // the chosen time source, e.g. "header.stamp", "record time"
  std::string clock_reason;  // why it was chosen
  std::size_t count = 0;
  double rate_hz = 0.0;  // median-interval rate
  double duration_s = 0.0;
  std::vector<Gap> gaps;  // intervals longer than the loader's gap threshold
};

// A continuous recording inside a log (a bag may hold two recordings an hour apart).
struct RecordingSegment {
  TimeNs start_ns = 0;
  TimeNs end_ns = 0;
};

struct DriveMetadata {
  std::vector<std::string> source_files;
  std::string format;  // e.g. "ros1-bag", "bagpy-csv", "nmea-text", "rosbag2-sqlite3"
  StreamInfo imu;
  StreamInfo gps;
  std::string mag_unit_detected;   // "gauss" | "tesla" | "microtesla" | "" (no magnetometer)
  std::string gyro_unit_detected;  // "rad/s" | "deg/s" | ...
  SensorMounting mounting = SensorMounting::kForwardFrd;
  std::vector<RecordingSegment> segments;
  std::vector<Warning> warnings;
  SkipCounts skipped;  // record-level problems, by kind

  void Warn(const std::string& code, const std::string& message) {
    warnings.push_back({code, message});
  }
  bool HasWarning(const std::string& code) const;
};

struct Drive {
  ImuSeries imu;
  GpsSeries gps;
  DriveMetadata metadata;
};

}  // namespace nav
