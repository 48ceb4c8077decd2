// The report's closed-form pipeline end to end: calibration from a circles recording, then yaw,
// speed, lateral check, lever arm and dead reckoning on a driving recording. Each step is the
// function of its own header; this only wires them and keeps every intermediate series (the
// report's figures 1-11) and says what could not be done (warnings).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nav/closed_form/dead_reckoning.h"
#include "nav/closed_form/heading.h"
#include "nav/closed_form/lanes.h"
#include "nav/closed_form/magnetometer.h"
#include "nav/closed_form/series.h"
#include "nav/closed_form/velocity.h"
#include "nav/core/drive.h"

namespace nav::closed_form {

enum class InitialYawSource {
  kMagnetometer,  // mean calibrated magnetometer yaw over the first initial_yaw_window_s
  kZero,          // 0 (the gyro yaw then is relative)
};

// Which yaw drives the dead reckoning (the report: the complementary filter).
enum class DeadReckoningYaw { kComplementary, kCalibratedMagnetometer, kGyro, kOnboard };

struct ClosedFormOptions {
  SoftIronOptions soft_iron;
  InitialYawSource initial_yaw = InitialYawSource::kMagnetometer;
  double initial_yaw_window_s = 1.0;  // [s]
  ComplementaryOptions complementary;
  StationaryOptions stationary;
  ForwardVelocityOptions forward_velocity;
  LeverArmOptions lever_arm;
  DeadReckoningOptions dead_reckoning;
  DeadReckoningYaw dead_reckoning_yaw = DeadReckoningYaw::kComplementary;
  double min_imu_rate_hz = 10.0;  // below this gyro integration is unreliable: warned [Hz]
  // A calibration estimated earlier (nav run --calibration-file): used when no circles
  // recording is given, instead of the identity (warning "calibration-from-file").
  std::optional<MagCalibration> given_calibration;
  // Threads of one Run: 1 runs every step in order; 2 runs the independent steps side by side
  // (the extraction's two halves; the heading chain beside the stop detection and the speed;
  // dead reckoning beside the lateral check and the lever arm). Every output is bit-identical
  // for every value. 0: DefaultPipelineThreads() (the hardware's, at most 2). Callers that
  // already run several pipelines in parallel (nav sweep) set 1.
  int threads = 0;
};

struct ClosedFormResult {
  TimeNs t0_ns = 0;  // origin of every t_s of the driving recording (its first IMU sample)
  // Calibration (figures 1-3), on the circles recording's own times.
  bool calibrated = false;
  ImuArrays circles;
  MagCalibrationResult calibration;  // identity calibration when !calibrated
  // Driving recording.
  ImuArrays imu;
  GpsArrays gps;
  double imu_rate_hz = 0.0;  // median-interval rates
  double gps_rate_hz = 0.0;
  bool has_mag = false;
  bool has_onboard = false;
  MagYawResult mag_yaw;  // figure 4
  double initial_yaw_rad = 0.0;
  std::vector<double> gyro_yaw_rad;     // figure 5
  ComplementaryResult complementary;    // figures 5-6
  std::vector<double> onboard_yaw_rad;  // figure 6 (unwrapped, NaN where absent)
  StationaryResult stationary;
  ForwardVelocityResult forward_velocity;  // figures 7-8
  GpsVelocityResult gps_velocity;          // figure 9
  LateralResult lateral;                   // figure 10
  LeverArmResult lever_arm;
  DeadReckoningYaw dead_reckoning_yaw_source = DeadReckoningYaw::kComplementary;  // as used
  DeadReckoningResult dead_reckoning;                                             // figure 11
  std::vector<Warning> warnings;

  bool HasWarning(const std::string& code) const;
  // The yaw series the dead reckoning used.
  const std::vector<double>& DeadReckoningYawSeries() const;
};

// Where one Run's CPU time goes, to see what the second thread gains (the benchmarks report it):
// the whole Run's CPU time over every thread, and each lane's of the three two-lane parts.
struct PipelineCpu {
  double total_s = 0.0;
  LaneCpu extraction, heading_speed, reckoning_lateral;
  // The CPU time on the longest chain: total minus the shorter lane of each part (what a Run
  // takes on two idle cores, less the threads' start and their contention for memory).
  double CriticalPathS() const;
};

class ClosedFormPipeline {
 public:
  explicit ClosedFormPipeline(ClosedFormOptions options) : options_(std::move(options)) {}
  // circles may be null (no calibration: identity, warned). A driving recording without an IMU
  // series gives a calibration-only result (warning "no-drive-imu"); throws nav::Error when there
  // is neither. `result` may be reused across runs: its buffers are kept.
  // `cpu`, when not null, receives the CPU times of the run.
  void Run(const Drive* circles, const Drive& drive, ClosedFormResult* result,
           PipelineCpu* cpu = nullptr) const;
  const ClosedFormOptions& options() const { return options_; }

 private:
  void Calibrate(const Drive* circles, ClosedFormResult* result) const;
  // Steps 3-5 (yaw) and steps 6-7 with the GPS ones (stop detection, speed): the two lanes.
  void Heading(ClosedFormResult* result) const;
  void Speed(const GpsSeries& gps, ClosedFormResult* result) const;
  enum class Part { kHeading, kSpeed, kLast };
  Part OnboardYawPart(const ClosedFormResult& result) const;
  ClosedFormOptions options_;
};

}  // namespace nav::closed_form
