#include "nav/closed_form/pipeline.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "nav/core/error.h"
#include "nav/signal/signal.h"

namespace nav::closed_form {

bool ClosedFormResult::HasWarning(const std::string& code) const {
  for (const Warning& w : warnings) {
    if (w.code == code) return true;
  }
  return false;
}

const std::vector<double>& ClosedFormResult::DeadReckoningYawSeries() const {
  switch (dead_reckoning_yaw_source) {
    case DeadReckoningYaw::kCalibratedMagnetometer:
      return mag_yaw.calibrated_yaw_enu_rad;
    case DeadReckoningYaw::kGyro:
      return gyro_yaw_rad;
    case DeadReckoningYaw::kOnboard:
      return onboard_yaw_rad;
    case DeadReckoningYaw::kComplementary:
      break;
  }
  return complementary.yaw_enu_rad;
}

namespace {

std::string Format(double value) {
  std::ostringstream s;
  s.precision(3);
  s << value;
  return s.str();
}

void Warn(ClosedFormResult* r, const std::string& code, const std::string& message) {
  r->warnings.push_back({code, message});
}

// The onboard yaw, copied and unwrapped in one pass.
void UnwrapOnboardYaw(ClosedFormResult* r) {
  const std::size_t n = r->imu.size();
  r->onboard_yaw_rad.resize(n);
  signal::Unwrapper unwrapper;
  for (std::size_t k = 0; k < n; ++k) {
    r->onboard_yaw_rad[k] = unwrapper.Next(r->imu.onboard_yaw_enu_rad[k]);
  }
}

double RateHz(const std::vector<double>& t_s) {
  const double dt = signal::MedianInterval(t_s);
  return dt > 0.0 ? 1.0 / dt : 0.0;
}

}  // namespace

void ClosedFormPipeline::Calibrate(const Drive* circles, ClosedFormResult* r) const {
  if ((circles == nullptr || circles->imu.empty()) && options_.given_calibration) {
    r->calibration.calibration = *options_.given_calibration;
    Warn(r, "calibration-from-file",
         "no circles recording: the magnetometer calibration given in a file is applied");
    return;
  }
  if (circles == nullptr || circles->imu.empty()) {
    Warn(r, "no-calibration",
         "no circles recording: the magnetometer is used uncalibrated (identity calibration)");
    return;
  }
  ExtractImu(circles->imu, circles->imu.samples.front().time_ns, &r->circles);
  if (!r->circles.HasMag()) {
    Warn(r, "no-calibration-magnetometer",
         "the circles recording has no magnetometer: identity calibration");
    return;
  }
  r->calibration =
      CalibrateMagnetometer(r->circles.mag_x_tesla, r->circles.mag_y_tesla, options_.soft_iron);
  r->calibrated = true;
}

double PipelineCpu::CriticalPathS() const {
  double path = total_s;
  for (const LaneCpu* part : {&extraction, &heading_speed, &reckoning_lateral}) {
    path -= std::min(part->first_s, part->second_s);
  }
  return path;
}

void ClosedFormPipeline::Run(const Drive* circles, const Drive& drive, ClosedFormResult* r,
                             PipelineCpu* cpu) const {
  const double start_cpu_s = ThreadCpuSeconds();
  if (cpu != nullptr) *cpu = PipelineCpu{};
  r->warnings.clear();
  r->calibrated = false;
  r->calibration = MagCalibrationResult{};
  if (drive.imu.size() < 2) {
    Calibrate(circles, r);
    if (circles == nullptr) {
      throw Error("closed-form pipeline: neither a driving IMU series nor a circles recording");
    }
    // Calibration only (e.g. a log whose driving IMU is missing): every drive series stays empty.
    ClosedFormResult calibration_only;
    calibration_only.calibrated = r->calibrated;
    calibration_only.circles = std::move(r->circles);
    calibration_only.calibration = std::move(r->calibration);
    calibration_only.warnings = std::move(r->warnings);
    *r = std::move(calibration_only);
    Warn(r, "no-drive-imu",
         "the driving recording has no IMU series: only the calibration was computed");
    return;
  }
  const ClosedFormOptions& o = options_;
  const int threads = o.threads > 0 ? o.threads : DefaultPipelineThreads();
  r->t0_ns = drive.imu.samples.front().time_ns;
  // The calibration (steps 1-2, on the circles recording) beside the drive's extraction; it costs
  // about a tenth of the extraction on the benchmark's drive (3-minute circles, 1-hour drive).
  constexpr double kCalibrationShare = 0.1;
  ExtractImuColumns(
      drive.imu, r->t0_ns, threads, &r->imu, cpu ? &cpu->extraction : nullptr,
      [&] { Calibrate(circles, r); }, kCalibrationShare);
  const ImuArrays& imu = r->imu;
  r->has_mag = imu.HasMag();
  r->has_onboard = imu.HasOnboard();

  // The heading lane (steps 3-5, yaw) reads the calibration and the IMU columns; the speed lane
  // (GPS, median interval, stop detection, steps 6-7) the IMU columns and the GPS fixes. Each
  // writes its own members of *r; neither warns (the warnings follow, in the order of the steps).
  RunTwoLanes(
      threads, [&] { Heading(r); }, [&] { Speed(drive.gps, r); },
      cpu ? &cpu->heading_speed : nullptr);
  const bool has_gps = r->gps.size() >= 2;

  // Warnings in the order of the steps.
  if (r->imu_rate_hz < o.min_imu_rate_hz) {
    Warn(r, "imu-low-rate",
         "IMU rate " + Format(r->imu_rate_hz) + " Hz is below " + Format(o.min_imu_rate_hz) +
             " Hz: too low for gyro integration (yaw and speed integrals are unreliable)");
  }
  if (!has_gps) Warn(r, "no-gps", "no GPS fixes with a position: no alignment, no GPS metrics");
  if (r->gps.skipped_non_finite + r->gps.skipped_zone_change + r->gps.skipped_non_increasing > 0) {
    Warn(r, "gps-fixes-skipped",
         std::to_string(r->gps.skipped_non_finite) + " fixes without position, " +
             std::to_string(r->gps.skipped_zone_change) + " in another UTM zone, " +
             std::to_string(r->gps.skipped_non_increasing) + " with non-increasing time skipped");
  }
  if (!r->has_mag) {
    Warn(r, "no-magnetometer",
         "the driving recording has no magnetometer: the complementary filter uses the gyro only");
  }
  if (r->stationary.windows.empty()) {
    Warn(r, "no-stationary-window",
         "no stationary window longer than " + Format(o.stationary.min_duration_s) +
             " s was found: the accelerometer bias is removed only once (constant offset)");
  }

  // Step 9 (dead reckoning) beside steps 8 and 10 (lateral check, lever arm): both read the
  // speed, only the dead reckoning the yaw.
  r->dead_reckoning_yaw_source = o.dead_reckoning_yaw;
  if (o.dead_reckoning_yaw == DeadReckoningYaw::kOnboard && !r->has_onboard) {
    Warn(r, "no-onboard-attitude", "no onboard yaw: dead reckoning uses the complementary filter");
    r->dead_reckoning_yaw_source = DeadReckoningYaw::kComplementary;
  }
  RunTwoLanes(
      threads,
      [&] {
        DeadReckoning(imu.t_s, r->DeadReckoningYawSeries(), r->forward_velocity.speed_mps,
                      has_gps ? &r->gps : nullptr, has_gps ? &r->gps_velocity : nullptr,
                      o.dead_reckoning, &r->dead_reckoning);
      },
      [&] {
        if (OnboardYawPart(*r) == Part::kLast) UnwrapOnboardYaw(r);
        LateralCheck(imu, r->forward_velocity.speed_mps, &r->lateral);
        LeverArm(imu, r->lateral, o.lever_arm, &r->lever_arm);
      },
      cpu ? &cpu->reckoning_lateral : nullptr);
  if (o.dead_reckoning.alignment == AlignmentMode::kEstimated && !r->dead_reckoning.aligned) {
    Warn(r, "alignment-failed",
         "no moving stretch of GPS faster than " + Format(o.dead_reckoning.moving_speed_mps) +
             " m/s: the dead-reckoning track is not aligned to GPS");
  }
  if (cpu != nullptr) {
    // The caller's thread, plus the second lanes when they ran on the other thread.
    cpu->total_s = ThreadCpuSeconds() - start_cpu_s;
    for (const LaneCpu* part : {&cpu->extraction, &cpu->heading_speed, &cpu->reckoning_lateral}) {
      if (part->second_on_worker) cpu->total_s += part->second_s;
    }
  }
}

// Where the onboard yaw is unwrapped: in the heading lane when the initial yaw needs it (no
// magnetometer), in the speed lane when the dead reckoning does, else beside the dead reckoning.
ClosedFormPipeline::Part ClosedFormPipeline::OnboardYawPart(const ClosedFormResult& r) const {
  if (!r.has_mag) return Part::kHeading;
  if (options_.dead_reckoning_yaw == DeadReckoningYaw::kOnboard) return Part::kSpeed;
  return Part::kLast;
}

void ClosedFormPipeline::Heading(ClosedFormResult* r) const {
  const ClosedFormOptions& o = options_;
  const ImuArrays& imu = r->imu;
  const std::size_t n = imu.size();
  MagnetometerYaw(imu.mag_x_tesla, imu.mag_y_tesla, r->calibration.calibration, &r->mag_yaw);
  if (OnboardYawPart(*r) == Part::kHeading) UnwrapOnboardYaw(r);
  r->initial_yaw_rad = 0.0;
  if (o.initial_yaw == InitialYawSource::kMagnetometer) {
    const std::vector<double>& source =
        r->has_mag ? r->mag_yaw.calibrated_yaw_enu_rad : r->onboard_yaw_rad;
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < n && imu.t_s[k] - imu.t_s[0] <= o.initial_yaw_window_s; ++k) {
      if (!std::isfinite(source[k])) continue;
      sum += source[k];
      ++count;
    }
    if (count) r->initial_yaw_rad = sum / static_cast<double>(count);
  }
  GyroYaw(imu.t_s, imu.gyro_z_radps, r->initial_yaw_rad, &r->gyro_yaw_rad);
  ComplementaryFilter(imu.t_s, r->gyro_yaw_rad, r->mag_yaw.calibrated_yaw_enu_rad, o.complementary,
                      &r->complementary);
}

void ClosedFormPipeline::Speed(const GpsSeries& gps, ClosedFormResult* r) const {
  const ClosedFormOptions& o = options_;
  ExtractGps(gps, r->t0_ns, &r->gps);
  r->gps_rate_hz = RateHz(r->gps.t_s);
  r->gps_velocity = GpsVelocity(r->gps);
  const bool has_gps = r->gps.size() >= 2;
  SetMedianInterval(&r->imu);
  r->imu_rate_hz = r->imu.median_dt_s > 0.0 ? 1.0 / r->imu.median_dt_s : 0.0;
  if (OnboardYawPart(*r) == Part::kSpeed) UnwrapOnboardYaw(r);
  DetectStationary(r->imu, has_gps ? &r->gps_velocity : nullptr, o.stationary, &r->stationary);
  ForwardVelocity(r->imu, r->stationary, o.forward_velocity, &r->forward_velocity);
}

}  // namespace nav::closed_form
