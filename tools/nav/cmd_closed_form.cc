// `nav closed-form`: the report's closed-form pipeline (docs/closed-form.md) from a circles log
// and a driving log; writes every step's series, the constants and the metrics (docs/metrics.md).
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "closed_form_options.h"
#include "command.h"
#include "command_api.h"
#include "nav/closed_form/pipeline.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/io/assembly/load.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/metrics/closed_form_output.h"
#include "run_internal.h"

namespace nav::cli {

namespace {

using closed_form::AlignmentMode;
using closed_form::ClosedFormOptions;
using closed_form::ComplementaryMode;
using closed_form::DeadReckoningYaw;
using closed_form::InitialYawSource;
using closed_form::OffsetSource;
using closed_form::PitchSource;
using closed_form::SoftIronAngleRule;

template <typename T>
T Choose(const std::string& option, const std::string& value,
         const std::vector<std::pair<std::string, T>>& table) {
  std::string names;
  for (const auto& [name, choice] : table) {
    if (name == value) return choice;
    AppendToList(names, name);
  }
  throw Error("--" + option + ": unknown value '" + value + "' (expected " + names + ")");
}

}  // namespace

void FinishClosedFormOptions(const ClosedFormChoices& c, ClosedFormOptions& o) {
  o.soft_iron.angle_rule = Choose<SoftIronAngleRule>(
      "soft-iron-angle", c.angle_rule,
      {{"asin", SoftIronAngleRule::kAsin}, {"atan2", SoftIronAngleRule::kAtan2}});
  o.initial_yaw = Choose<InitialYawSource>(
      "initial-yaw", c.initial_yaw,
      {{"magnetometer", InitialYawSource::kMagnetometer}, {"zero", InitialYawSource::kZero}});
  o.complementary.mode =
      Choose<ComplementaryMode>("cf-mode", c.cf_mode,
                                {{"report", ComplementaryMode::kReportBlend},
                                 {"first-order", ComplementaryMode::kFirstOrder}});
  o.forward_velocity.pitch_source =
      Choose<PitchSource>("pitch-source", c.pitch_source,
                          {{"auto", PitchSource::kAuto},
                           {"onboard", PitchSource::kOnboard},
                           {"accelerometer", PitchSource::kAccelerometer},
                           {"none", PitchSource::kNone}});
  o.forward_velocity.offset_source =
      Choose<OffsetSource>("accel-offset", c.offset_source,
                           {{"stationary", OffsetSource::kStationaryMean},
                            {"mean", OffsetSource::kMean},
                            {"none", OffsetSource::kNone}});
  o.dead_reckoning.alignment = Choose<AlignmentMode>("alignment", c.alignment,
                                                     {{"estimated", AlignmentMode::kEstimated},
                                                      {"fixed", AlignmentMode::kFixedAngle},
                                                      {"none", AlignmentMode::kNone}});
  o.dead_reckoning_yaw =
      Choose<DeadReckoningYaw>("dr-yaw", c.dr_yaw,
                               {{"complementary", DeadReckoningYaw::kComplementary},
                                {"magnetometer", DeadReckoningYaw::kCalibratedMagnetometer},
                                {"gyro", DeadReckoningYaw::kGyro},
                                {"onboard", DeadReckoningYaw::kOnboard}});
}

po::options_description ClosedFormOptionsDescription(ClosedFormOptions& o, ClosedFormChoices& c,
                                                     metrics::ClosedFormMetricsOptions& m) {
  po::options_description d("Closed-form pipeline (defaults: the report's values)");
  auto& sv = o.stationary;
  auto& fv = o.forward_velocity;
  auto& dr = o.dead_reckoning;
  d.add_options()
      // Steps 1-2: calibration.
      ("soft-iron-angle", po::value(&c.angle_rule)->default_value(c.angle_rule),
       "soft-iron angle of the farthest point: asin (report, theta = asin(y/r); wrong when that "
       "point has x < 0) or atan2")(
          "soft-iron-rotate-back", po::value(&o.soft_iron.rotate_back)->default_value(false),
          "rotate the calibrated field back by +theta (the report does not) [bool]")
      // Steps 3-5: yaw.
      ("initial-yaw", po::value(&c.initial_yaw)->default_value(c.initial_yaw),
       "initial gyro yaw: magnetometer (mean calibrated magnetometer yaw at the start) or zero")(
          "initial-yaw-window",
          po::value(&o.initial_yaw_window_s)->default_value(o.initial_yaw_window_s),
          "averaging window of the initial yaw [s]")(
          "cf-mode", po::value(&c.cf_mode)->default_value(c.cf_mode),
          "complementary filter: report (alpha*yaw_gyro + (1-alpha)*yaw_mag) or first-order "
          "(high-pass gyro yaw + low-pass magnetometer yaw)")(
          "cf-alpha", po::value(&o.complementary.alpha)->default_value(o.complementary.alpha),
          "report blend weight of the gyro yaw [-]")(
          "cf-cutoff",
          po::value(&o.complementary.cutoff_hz)->default_value(o.complementary.cutoff_hz),
          "first-order filter crossover frequency (tau = 1/(2 pi fc)) [Hz]")
      // Step 6: stationary windows and forward velocity.
      ("stationary-window", po::value(&sv.window_s)->default_value(sv.window_s),
       "moving-variance window of the stationary detector [s]")(
          "stationary-accel-std",
          po::value(&sv.accel_std_threshold_mps2)->default_value(sv.accel_std_threshold_mps2),
          "stationary when the moving std of accel x is below [m/s^2]")(
          "stationary-gyro-std",
          po::value(&sv.gyro_std_threshold_radps)->default_value(sv.gyro_std_threshold_radps),
          "... and the moving std of the gyro norm is below [rad/s]")(
          "stationary-gps-speed",
          po::value(&sv.gps_speed_threshold_mps)->default_value(sv.gps_speed_threshold_mps),
          "... and the GPS speed (where available) is below [m/s]")(
          "stationary-use-gps", po::value(&sv.use_gps)->default_value(sv.use_gps),
          "combine the IMU test with GPS speed [bool]")(
          "min-stationary", po::value(&sv.min_duration_s)->default_value(sv.min_duration_s),
          "a stop must last this long to correct the bias (report: 5) [s]")(
          "pitch-source", po::value(&c.pitch_source)->default_value(c.pitch_source),
          "mean pitch for a_x cos(pitch): auto, onboard (report), accelerometer, none")(
          "accel-offset", po::value(&c.offset_source)->default_value(c.offset_source),
          "constant accel x offset: stationary (mean over stops), mean (whole drive), none")(
          "vibration-threshold",
          po::value(&fv.vibration_threshold_mps2)->default_value(fv.vibration_threshold_mps2),
          "|a_x| below this is set to 0 (report: 0.3) [m/s^2]")(
          "window-accel-bias",
          po::value(&fv.remove_window_accel_bias)->default_value(fv.remove_window_accel_bias),
          "subtract each stop's mean acceleration from later samples (report) [bool]")(
          "window-velocity",
          po::value(&fv.remove_window_velocity)->default_value(fv.remove_window_velocity),
          "subtract each stop's mean speed from later samples [bool]")(
          "clamp-negative", po::value(&fv.clamp_negative)->default_value(fv.clamp_negative),
          "clamp negative speed to 0 [bool]")
      // Step 10: lever arm.
      ("min-omega-dot",
       po::value(&o.lever_arm.min_abs_omega_dot_radps2)
           ->default_value(o.lever_arm.min_abs_omega_dot_radps2),
       "x_c uses samples with |omegadot| at least this (report: all finite) [rad/s^2]")
      // Step 9: dead reckoning.
      ("alignment", po::value(&c.alignment)->default_value(c.alignment),
       "dead-reckoning alignment to GPS: estimated (first moving stretch), fixed (angle below), "
       "none")("alignment-duration",
               po::value(&dr.alignment_duration_s)->default_value(dr.alignment_duration_s),
               "length of the first moving GPS stretch used for the alignment [s]")(
          "alignment-speed", po::value(&dr.moving_speed_mps)->default_value(dr.moving_speed_mps),
          "GPS speed that starts the moving stretch [m/s]")(
          "fixed-rotation", po::value(&dr.fixed_rotation_deg)->default_value(dr.fixed_rotation_deg),
          "rotation for --alignment fixed (report: 115, counter-clockwise) [deg]")(
          "dr-yaw", po::value(&c.dr_yaw)->default_value(c.dr_yaw),
          "yaw used for dead reckoning: complementary (report), magnetometer, gyro, onboard")
      // Metrics.
      ("heading-min-speed",
       po::value(&m.heading.min_speed_mps)->default_value(m.heading.min_speed_mps),
       "heading metrics use GPS intervals faster than this [m/s]")(
          "drift-horizons",
          po::value(&m.drift.horizons_s)
              ->multitoken()
              ->default_value(m.drift.horizons_s, "10 30 60 120 300"),
          "dead-reckoning drift horizons after the alignment stretch [s]")(
          "outage-durations",
          po::value(&m.outage.durations_s)
              ->multitoken()
              ->default_value(m.outage.durations_s, "30 60 120"),
          "GPS-outage lengths evaluated [s]")(
          "outage-spacing", po::value(&m.outage.spacing_s)->default_value(m.outage.spacing_s),
          "outages start every [s]")(
          "outage-margin", po::value(&m.outage.margin_s)->default_value(m.outage.margin_s),
          "first/last outage this far from the drive's ends [s]")(
          "closed-form-threads", po::value(&o.threads)->default_value(o.threads),
          "threads of one pipeline run (and of nav closed-form's file writing): 1, 2, or 0 for "
          "the hardware's capped at 2 (the results do not depend on it)");
  return d;
}

bool IsClosedFormParameter(const std::string& key) {
  ClosedFormOptions options;
  ClosedFormChoices choices;
  metrics::ClosedFormMetricsOptions metric_options;
  return ClosedFormOptionsDescription(options, choices, metric_options).find_nothrow(key, false) !=
         nullptr;
}

void ApplyClosedFormParameters(const std::vector<std::pair<std::string, std::string>>& values,
                               ClosedFormOptions* options,
                               metrics::ClosedFormMetricsOptions* metric_options) {
  *options = ClosedFormOptions{};
  *metric_options = metrics::ClosedFormMetricsOptions{};
  ClosedFormChoices choices;
  po::options_description description =
      ClosedFormOptionsDescription(*options, choices, *metric_options);
  std::vector<std::string> args;
  for (const auto& [key, value] : values) args.push_back("--" + key + "=" + value);
  po::variables_map map;
  po::store(po::command_line_parser(args).options(description).run(), map);
  po::notify(map);
  FinishClosedFormOptions(choices, *options);
}

bool ParseClosedFormCommand(const std::vector<std::string>& args, ClosedFormCommand* command) {
  RecordingInputs& in = command->inputs;
  std::string mounting;
  ClosedFormChoices choices;
  po::options_description io("Input and output");
  io.add_options()("calibration", po::value(&in.calibration_logs)->composing(),
                   "circles recording for the magnetometer calibration (repeatable: several "
                   "files of one recording)")(
      "drive", po::value(&in.drive_logs)->composing(),
      "driving recording (repeatable: several files of one recording); without it, or without "
      "an IMU in it, only the calibration is computed")("out", po::value(&in.out_dir),
                                                        "output folder for the CSV files");
  po::options_description all;
  all.add(io)
      .add(LoadOptionsDescription(in.load, mounting))
      .add(RoleSegmentsDescription(in.segments))
      .add(ClosedFormOptionsDescription(command->options, choices, command->metrics));
  po::variables_map values;
  if (!ParseCommandLine("closed-form",
                        "[--calibration CIRCLES_LOG]... [--drive DRIVE_LOG]... --out DIR", args,
                        all, po::positional_options_description(), values)) {
    return false;
  }
  FinishLoadOptions(mounting, in.load);
  FinishClosedFormOptions(choices, command->options);
  command->options.min_imu_rate_hz = in.load.min_imu_rate_hz;
  return true;
}

namespace {

// Begin/End of a stage when there is a progress printer (nav closed-form), nothing otherwise
// (the library entry point SolveClosedForm).
struct Stages {
  run::Progress* progress = nullptr;
  void Begin(const std::string& stage) const {
    if (progress != nullptr) progress->Begin(stage);
  }
  void End(const std::string& detail) const {
    if (progress != nullptr) progress->End(detail);
  }
};

// User + system CPU time of the process, every thread [s].
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto seconds = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// SolveClosedForm by stages: loading, the pipeline's steps alone, their metrics.
ClosedFormOutputs SolveClosedFormStages(const ClosedFormCommand& command, std::ostream& log,
                                        const Stages& stages) {
  const RecordingInputs& in = command.inputs;
  if (in.calibration_logs.empty() && in.drive_logs.empty()) {
    throw Error("nothing to do: give --drive and/or --calibration");
  }
  Drive circles;
  stages.Begin("load calibration");
  if (!in.calibration_logs.empty()) {
    circles = LoadDrive(in.calibration_logs, WithSegment(in.load, in.segments.calibration));
    PrintWarnings(log, "calibration log", circles.metadata.warnings);
  }
  stages.End(in.calibration_logs.empty() ? std::string("none")
                                         : std::to_string(circles.imu.size()) + " IMU samples");
  Drive drive;
  stages.Begin("load drive");
  if (!in.drive_logs.empty()) {
    drive = LoadDrive(in.drive_logs, WithSegment(in.load, in.segments.drive));
    PrintWarnings(log, "drive log", drive.metadata.warnings);
    // With circles, a drive without IMU still gives the calibration (warning no-drive-imu).
    if (in.calibration_logs.empty()) {
      RequireDriveImu(drive, in.drive_logs, "closed-form",
                      "at least 2 (or --calibration alone for the calibration only)");
    }
  }
  stages.End(in.drive_logs.empty() ? std::string("none")
                                   : std::to_string(drive.imu.size()) + " IMU samples, " +
                                         std::to_string(drive.gps.size()) + " GPS fixes");
  ClosedFormOutputs outputs;
  // The steps alone (calibration, yaws, filter, velocity, lateral, lever arm, dead reckoning):
  // the work the Python peer's pipeline_s times.
  stages.Begin("closed-form steps");
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  closed_form::ClosedFormPipeline(command.options)
      .Run(in.calibration_logs.empty() ? nullptr : &circles, drive, &outputs.result);
  const double cpu_ms = 1e3 * (ProcessCpuSeconds() - cpu_start);
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start)
          .count();
  char timing[96];
  std::snprintf(timing, sizeof(timing), "wall %.3f ms, CPU %.3f ms (all threads), ", wall_ms,
                cpu_ms);
  stages.End(timing + std::to_string(outputs.result.warnings.size()) + " warnings");
  PrintWarnings(log, "closed-form", outputs.result.warnings);
  stages.Begin("metrics and GPS outages");
  outputs.metrics = metrics::EvaluateClosedForm(outputs.result, command.metrics);
  stages.End(std::to_string(outputs.metrics.rows.size()) + " metrics");
  return outputs;
}

}  // namespace

ClosedFormOutputs SolveClosedForm(const ClosedFormCommand& command, std::ostream& log) {
  return SolveClosedFormStages(command, log, Stages{});
}

int RunClosedForm(const std::vector<std::string>& args) {
  ClosedFormCommand command;
  if (!ParseClosedFormCommand(args, &command)) return 0;
  const std::string& out_dir = command.inputs.out_dir;
  if (out_dir.empty()) throw po::error("the option '--out' is required but missing");
  run::Progress progress(std::cout, 1, 5);
  const ClosedFormOutputs outputs = SolveClosedFormStages(command, std::cout, Stages{&progress});
  progress.Begin("files");
  const std::vector<std::string> written = metrics::WriteClosedFormFiles(
      outputs.result, outputs.metrics, out_dir, command.options.threads);
  progress.End(std::to_string(written.size()) + " files");

  std::cout << "\nEstimated constants\n";
  for (const metrics::MetricsRow& row : metrics::ClosedFormConstants(outputs.result)) {
    std::cout << "  " << row.metric << " = " << row.value << " " << row.unit << "\n";
  }
  std::cout << "\nMetrics\n"
            << outputs.metrics.ToText() << "\nwrote " << written.size() << " files to " << out_dir
            << "\n";
  return 0;
}

}  // namespace nav::cli
