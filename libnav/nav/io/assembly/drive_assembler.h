// The rules AssembleDrive (nav/io/assembly/load.h) applies to real logs, exposed one by one so
// tests can check each on small hand-built data. Each rule says which real log it comes from;
// docs/loading.md lists them with their warning codes.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "nav/core/drive.h"
#include "nav/core/frames.h"
#include "nav/core/time.h"

namespace nav {

// A unit decision: the factor to SI, the unit's name and why.
struct UnitDecision {
  std::string unit;    // "tesla", "gauss", "microtesla", "rad/s", "deg/s", "rad/s-twice", "unknown"
  double to_si = 1.0;  // multiply the log's values by this
  std::string reason;
  std::string warning;  // warning code to raise, "" for none
};

// Magnetometer unit from the median field magnitude (patel-avish and ampomah-i log gauss,
// ramirez-adr tesla): Earth's field is 25-65 uT; inside a car hard iron adds up to ~2x, and a
// weak magnetometer reads less, so the bands are 5-300 uT expressed in each unit.
UnitDecision MagUnitFromMagnitude(double median_norm);

// Magnetometer unit from the ratio of the decoded field to the same row's $VNYMR field (always
// gauss): 1 -> gauss, 1e-4 -> tesla, 100 -> microtesla. Returns unit "" when the ratio fits none.
UnitDecision MagUnitFromSentenceRatio(double median_ratio);

// Gyro scale from the ratio of the decoded rate to the same row's $VNYMR rate (rad/s): 1 is right,
// pi/180 means a driver converted rad/s "to rad/s" again, 180/pi means deg/s. "" when unclear.
UnitDecision GyroUnitFromSentenceRatio(double median_ratio);

// Gyro scale from the onboard heading rate: the VN-100's yaw is integrated from its own gyro, so
// d(heading)/dt (clockwise) should equal the down-axis rate (gyro z of the FRD sensor). The
// least-squares slope k = sum(g h') / sum(h'^2) is 1 in rad/s, 180/pi for deg/s, pi/180 for
// rad/s converted twice (|k| is used: an ENU yaw turns the other way). Needs turning (rms heading
// rate > 0.05 rad/s) and 10 samples; unit "" otherwise.
UnitDecision GyroUnitFromHeadingRate(const std::vector<double>& gyro_down,
                                     const std::vector<double>& heading_rad,
                                     const std::vector<TimeNs>& times);

// Gyro scale from magnitudes alone: a car never turns at 8 rad/s (458 deg/s), so a 99.9th
// percentile above that is deg/s; a 99th percentile below 0.02 rad/s while the accelerometer
// shows motion (horizontal std > 0.5 m/s^2) suggests rad/s converted twice (warned, not changed).
UnitDecision GyroUnitFromMagnitude(const std::vector<double>& gyro_norms,
                                   const std::vector<double>& horizontal_accel);

// Gyro scale from accel-consistent turning: in a steady turn the lateral specific force is the
// centripetal acceleration, a_y = v * omega (vehicle frame, v the GPS speed). Per GPS interval with
// v > 3 m/s, the slope k = sum(a_y v w) / sum((v w)^2) of a_y against v times the mean gyro z is 1
// for rad/s, about 180/pi when the gyro is pi/180 too small and pi/180 when it is in deg/s.
// Needs 10 turning intervals (|v w| > 0.3 m/s^2); unit "" otherwise. Only warned by the loader.
UnitDecision GyroUnitFromTurning(const ImuSeries& imu, const GpsSeries& gps);

// Sensor x direction from speed changes: over windows of 4-8 s between GPS speeds (each from the
// fixes two before and two after, 4 s baselines at 1 Hz), the integral of the vehicle-frame accel
// x, dv_imu = integral(a_x dt) [m/s], should follow the GPS speed change dv_gps [m/s]. The
// centred least-squares slope k = cov(dv_imu, dv_gps) / var(dv_gps) (the intercept absorbs
// accelerometer bias and road grade) is about +1 when the mounting is right and about -1 when the
// sensor's x points the other way (a sensor mounted backward read with --mounting forward, or the
// reverse). Needs 10 windows with |dv_gps| > 1 m/s and |correlation| > 0.7; unit "" otherwise.
// Returns unit "forward" (as configured) or "reversed" (warning mounting-backward-suspected).
// A drive mostly in reverse gear would look reversed: the loader only warns.
UnitDecision MountingFromSpeedChanges(const ImuSeries& imu, const GpsSeries& gps);

// The VN-100 attitude (compass heading, pitch, roll, degrees, NED Euler angles of the sensor) as
// the vehicle's: yaw_enu = pi/2 - heading; a backward-mounted sensor faces the other way (heading
// + 180 deg) and sees pitch and roll negated.
OnboardAttitude OnboardFromVn100(SensorMounting mounting, double heading_deg, double pitch_deg,
                                 double roll_deg);

// Z-Y-X Euler angles (yaw, pitch, roll) [rad] of a quaternion (x, y, z, w).
Eigen::Vector3d QuaternionToYawPitchRoll(const Eigen::Vector4d& xyzw);

// ampomah-i: the driver built imu.orientation with quaternion_from_euler(yaw, pitch, roll) fed
// the $VNYMR degrees as radians, with roll and yaw swapped. True when `xyzw` is that quaternion
// of the sentence's (yaw, pitch, roll) [deg] (either argument order).
bool QuaternionFromDegreesAsRadians(const Eigen::Vector4d& xyzw, double yaw_deg, double pitch_deg,
                                    double roll_deg);

// The timeline rules: which rows to keep, in order, and why the others were skipped. A row is
// skipped when its time is missing ("missing time stamp"), equal to the last kept time
// ("duplicate time stamp"), earlier than it ("time going backwards"), or a single sample that
// jumps ahead of both neighbours that agree with each other ("time spike").
struct TimelineFilter {
  std::vector<std::size_t> kept;
  SkipCounts skipped;
};
TimelineFilter FilterTimeline(const std::vector<TimeNs>& times);

// Intervals longer than gap_factor x the median interval.
std::vector<Gap> FindGaps(const std::vector<TimeNs>& times, double gap_factor);

// Continuous recordings: a pause longer than segment_gap_s starts a new one (ramirez-adr circles:
// two recording runs 4797 s apart in one bag).
std::vector<RecordingSegment> SplitSegments(std::vector<TimeNs> times, double segment_gap_s);

// Median-interval rate [Hz] (0 for fewer than two samples).
double MedianRateHz(const std::vector<TimeNs>& times);

}  // namespace nav
