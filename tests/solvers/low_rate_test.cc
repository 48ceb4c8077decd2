// GPS-free dead reckoning and low IMU rates (docs/solvers/dead-reckoning.md, "GPS-free dead
// reckoning" and "Low-rate IMU logs"): the held globals, the keyframe stride and noise densities
// that follow the IMU rate (and the joint densities given instead), and the real logs
// (ramirez-adr's 1 Hz IMU, patel-avish, ampomah-i), on which the optimised estimates must be at
// least as good as the closed form's on every GPS metric.
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/closed_form/pipeline.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/load.h"
#include "nav/pipeline/comparison.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/mag_calibration.h"
#include "solvers/test_helpers.h"

namespace nav::solvers {
namespace {

TEST(LowRate, KeyframeStrideKeepsTheIntervalAtMostTheLimit) {
  pipeline::OptimiseSettings s;                      // stride 8, at most 2 s
  EXPECT_EQ(pipeline::KeyframeStride(s, 0.025), 8);  // 40 Hz: 0.2 s, unchanged
  EXPECT_EQ(pipeline::KeyframeStride(s, 0.1), 8);    // 10 Hz: 0.8 s
  EXPECT_EQ(pipeline::KeyframeStride(s, 0.5), 4);    // 2 Hz: 2 s
  EXPECT_EQ(pipeline::KeyframeStride(s, 1.0), 2);    // 1 Hz: 2 s
  EXPECT_EQ(pipeline::KeyframeStride(s, 5.0), 1);    // never below 1
  s.max_keyframe_interval_s = 0.0;
  EXPECT_THROW(pipeline::CheckOptimiseSettings(s), Error);
}

TEST(LowRate, RateAwareDensityIsTheRectangleRulesDiscretisationError) {
  // dx = (1, -1, 1, -1): RMS 1; q = 1 * sqrt(1 s) / 2 = 0.5 at 1 Hz.
  const std::vector<double> x = {0.0, 1.0, 0.0, 1.0, 0.0};
  EXPECT_DOUBLE_EQ(pipeline::RateAwareDensity(1e-3, x, 1.0), 0.5);
  // At 40 Hz the same steps give 1 * sqrt(0.025) / 2 = 0.079; a larger sensor density wins.
  EXPECT_NEAR(pipeline::RateAwareDensity(1e-3, x, 0.025), std::sqrt(0.025) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(pipeline::RateAwareDensity(0.2, x, 0.025), 0.2);
  // Non-finite samples are skipped; nothing usable leaves the sensor's density.
  EXPECT_DOUBLE_EQ(pipeline::RateAwareDensity(0.02, {kNaN, 1.0, kNaN}, 1.0), 0.02);
}

TEST(LowRate, GivenJointDensitiesReplaceTheDataOnes) {
  // GIVEN a one-lap simulated city drive and its donuts
  const testing::DonutsAndCity recorded = testing::SimulateDonutsAndCity(17, 3, 12.0, 4.0, 1);
  pipeline::OptimiseSettings s;
  s.gps_error_model = "white";
  // WHEN the pipeline runs with its densities from the data and with two of them given
  const pipeline::OptimiseResult from_data =
      pipeline::RunOptimisePipeline(recorded.donuts.drive, recorded.drive.drive, s);
  s.joint_densities.gyro_radps_per_sqrt_hz = 2e-4;
  s.joint_densities.accel_mps2_per_sqrt_hz = 0.05;
  const pipeline::OptimiseResult given =
      pipeline::RunOptimisePipeline(recorded.donuts.drive, recorded.drive.drive, s);
  // THEN the given ones are the joint smoother's, the others as from the data
  EXPECT_EQ(given.joint_options.gyro_noise_density_radps_per_sqrt_hz, 2e-4);
  EXPECT_EQ(given.joint_options.accel_noise_density_mps2_per_sqrt_hz, 0.05);
  EXPECT_NE(from_data.joint_options.accel_noise_density_mps2_per_sqrt_hz, 0.05);
  EXPECT_EQ(given.joint_options.lateral_accel_noise_density_mps2_per_sqrt_hz,
            from_data.joint_options.lateral_accel_noise_density_mps2_per_sqrt_hz);
  EXPECT_NE(given.joint.summary.final_cost, from_data.joint.summary.final_cost);
  // ... and a negative one is refused
  s.joint_densities.motion_m_per_sqrt_s = -0.05;
  EXPECT_THROW(pipeline::CheckOptimiseSettings(s), Error);
}

// A short simulated drive (40 Hz) as joint smoother input, GPS in the simulator's ENU frame.
JointSmootherInput SimulatedInput(sim::SimulatedDrive* out) {
  sim::SimulationConfig config;
  config.seed = 6;
  *out = sim::Simulate(config, sim::ParseRouteText("yaw_deg 0\nspeed 10\nstraight 300\n"
                                                   "turn left 20 90\nstraight 300\nstop 5\n"
                                                   "turn right 15 90\nstraight 200\nlaps 2\n",
                                                   "test", 10.0));
  // The magnetometer calibrated on donuts of the same car (another seed).
  config.seed = 5;
  std::vector<Eigen::Vector2d> xy;
  for (const auto& s : sim::Simulate(config, sim::DonutsRoute(3, 12.0, 4.0)).drive.imu.samples) {
    xy.push_back(s.mag_tesla.head<2>());
  }
  const MagCalibrationOptions mag_options;
  const MagCalibration2d calibration = FitMagEllipse(xy, mag_options).calibration;
  JointSmootherInput input;
  const auto& imu = out->drive.imu.samples;
  const double t0 = NanosToSeconds(imu.front().time_ns);
  for (std::size_t k = 0; k < imu.size(); ++k) {
    input.time_s.push_back(NanosToSeconds(imu[k].time_ns) - t0);
    input.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    input.forward_accel_mps2.push_back(imu[k].accel_mps2.x());
    input.lateral_accel_mps2.push_back(imu[k].accel_mps2.y());
    input.mag_yaw_enu_rad.push_back(
        CalibratedYawEnu(calibration, Eigen::Vector2d(imu[k].mag_tesla.head<2>())));
  }
  const auto& k = out->truth.constants;
  const LocalEnu enu(k.origin_latitude_deg, k.origin_longitude_deg, k.origin_altitude_m);
  for (const auto& fix : out->drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    input.gps.push_back({NanosToSeconds(fix.time_ns) - t0, p.head<2>(), fix.hdop});
  }
  return input;
}

TEST(LowRate, GlobalsHeldAtTheLearnedValues) {
  sim::SimulatedDrive drive;
  const JointSmootherInput input = SimulatedInput(&drive);
  JointSmootherOptions options;
  options.heading_offset_initial_rad = -drive.truth.constants.declination_rad;
  options.compute_covariance = false;
  const JointSmootherResult learned = SmoothDrive(input, options);
  ASSERT_TRUE(std::isfinite(learned.mag_heading_scatter_rad));
  EXPECT_GT(learned.mag_heading_scatter_rad, 0.0);
  EXPECT_LT(learned.mag_heading_scatter_rad, 0.1);  // a good simulated calibration: a few deg

  JointSmootherOptions held = WithGlobalsHeld(options, learned);
  EXPECT_TRUE(held.hold_globals);
  EXPECT_FALSE(held.estimate_gps_delay);
  EXPECT_DOUBLE_EQ(held.gps_latency_s, learned.gps_latency_s);
  // sigma = q / sqrt(dt_mag): the density is raised to the scatter only where that is larger.
  EXPECT_DOUBLE_EQ(
      held.mag_heading_noise_density_rad_per_sqrt_hz,
      std::max(options.mag_heading_noise_density_rad_per_sqrt_hz,
               learned.mag_heading_scatter_rad * std::sqrt(options.mag_sample_interval_s)));
  held.gps_mode = GpsMode::kOutages;
  held.outages = {{60.0, input.time_s.back() + 1.0}};  // GPS for the first minute only
  const JointSmootherResult reckoned = SmoothDrive(input, held);
  EXPECT_LT(reckoned.gps_factors, learned.gps_factors);
  ASSERT_EQ(reckoned.globals.size(), learned.globals.size());
  for (std::size_t g = 0; g < learned.globals.size(); ++g) {
    EXPECT_FALSE(reckoned.globals[g].estimated) << learned.globals[g].name;
    EXPECT_NEAR(reckoned.globals[g].value, learned.globals[g].value, 1e-12)
        << learned.globals[g].name;
  }
}

// Closed-form and optimised on one recording, the dead-reckoning rows of nav compare.
pipeline::ComparisonTable Compare(const Drive& circles, const Drive& drive,
                                  pipeline::OptimiseResult* optimised) {
  closed_form::ClosedFormResult closed;
  closed_form::ClosedFormPipeline(closed_form::ClosedFormOptions{}).Run(&circles, drive, &closed);
  *optimised = pipeline::RunOptimisePipeline(circles, drive, pipeline::OptimiseSettings{});
  pipeline::CompareOptions options;
  options.outages = false;
  return pipeline::CompareClosedFormAndOptimised(closed, *optimised, options, nullptr);
}

// Every row measured against GPS on both sides (heading, speed, dead reckoning, magnetometer
// quality; the counts left out, the mean speed error by magnitude: tools/make_results.sh's real
// data verdict without the outage rows): optimised at most the closed form's.
void ExpectAtLeastAsGoodAsClosedForm(const pipeline::ComparisonTable& table,
                                     const std::string& name, int expected_rows) {
  int rows = 0;
  for (const pipeline::ComparisonRow& row : table.rows) {
    const bool measured = row.group == "heading" || row.group == "speed" ||
                          row.group == "dead_reckoning" || row.group == "magnetometer";
    const bool count =
        row.metric.size() >= 5 && row.metric.compare(row.metric.size() - 5, 5, "count") == 0;
    if (!measured || count || std::isnan(row.closed_form) || std::isnan(row.optimised)) continue;
    ++rows;
    const bool signed_error = row.metric == "mean_error";
    const double closed = signed_error ? std::fabs(row.closed_form) : row.closed_form;
    const double optimised = signed_error ? std::fabs(row.optimised) : row.optimised;
    std::cout << "[ metric ] " << name << " " << row.group << "/" << row.metric << ": closed-form "
              << row.closed_form << ", optimised " << row.optimised << "\n";
    EXPECT_LE(optimised, closed) << name << " " << row.group << "/" << row.metric;
  }
  EXPECT_EQ(rows, expected_rows) << name;
}

// The joint smoother's lateral accelerometer factors (little leverage: their whitened RMS at the
// solution is the noise's) weighted as the data scatter, with the densities nav optimise takes
// from the drive (docs/solvers/joint-smoother.md, "Noise densities against the data"): RMS within
// [0.5, 1.25]. The fixed 0.03 m/s^2/sqrt(Hz) gave 1.55 (ramirez-adr), 2.02 (patel-avish), 1.33
// (ampomah-i).
void ExpectLateralAccelFitsTheData(const pipeline::OptimiseResult& o, const std::string& name) {
  double rms = std::numeric_limits<double>::quiet_NaN();
  for (const JointFactorFamily& f : o.joint.factor_families) {
    if (f.name == "lateral_accel") rms = f.rms_whitened;
  }
  std::cout << "[ metric ] " << name << " joint lateral accelerometer: whitened RMS " << rms
            << " at q_y " << o.joint_options.lateral_accel_noise_density_mps2_per_sqrt_hz
            << " m/s^2/sqrt(Hz)\n";
  EXPECT_GT(rms, 0.5) << name;
  EXPECT_LT(rms, 1.25) << name;
}

TEST(LowRate, RamirezOneHertzAtLeastAsGoodAsClosedForm) {
  NAV_REQUIRE_SHARED(circles_dir, "ramirez-adr/LAB4/src/data/data_going_in_circles");
  NAV_REQUIRE_SHARED(drive_dir, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg_dir, "ramirez-adr/msg");
  LoadOptions load;
  load.msg_paths = {msg_dir};  // the custom .msg definitions (the bags have none)
  const Drive drive = LoadDrive({drive_dir}, load);
  // MANIFEST: driving bag 1258 IMU messages at 1.0 Hz, 1255 GPS fixes.
  ASSERT_EQ(drive.imu.size(), 1258u);
  ASSERT_EQ(drive.gps.size(), 1255u);
  pipeline::OptimiseResult o;
  const pipeline::ComparisonTable table = Compare(LoadDrive({circles_dir}, load), drive, &o);
  EXPECT_NEAR(o.imu_dt_s, 1.0, 0.01);
  EXPECT_EQ(o.keyframe_stride, 2);  // 8 samples would be 8 s
  EXPECT_FALSE(o.tilt_modelled);
  // The 1 Hz gyro's rectangle-rule error is far above the VN-100's noise density.
  EXPECT_GT(o.joint_options.gyro_noise_density_radps_per_sqrt_hz,
            10.0 * JointSmootherOptions{}.gyro_noise_density_radps_per_sqrt_hz);
  // Its magnetometer scatters 15 deg about the GPS-aided heading, far above 0.34 deg per factor:
  // the error model learns a disturbance of several degrees (docs/solvers/mag-error-model.md;
  // 9.6 deg, 11.6 s), not a re-weighting of every factor.
  EXPECT_GT(o.mag_reweight.whitened_rms_before, 10.0);
  EXPECT_EQ(o.mag_reweight.passes, 0);
  ASSERT_TRUE(o.joint_options.mag_error.On());
  EXPECT_EQ(o.mag_error.source, "gps");
  EXPECT_GT(o.joint_options.mag_error.sigma_rad, 5.0 * M_PI / 180.0);
  // Heading 6, speed 3, magnetometer 2, dead reckoning 7 (10, 30, 60, 120, 300 s and the final
  // error in m and %: the 1257 s drive has them all).
  ExpectAtLeastAsGoodAsClosedForm(table, "ramirez", 18);
  ExpectLateralAccelFitsTheData(o, "ramirez");
}

TEST(LowRate, PatelCirclesAtLeastAsGoodAsClosedForm) {
  NAV_REQUIRE_SHARED(path, "patel-avish/LAB4/Data/donut.zip");
  const Drive drive = LoadDrive({path}, LoadOptions{});
  ASSERT_EQ(drive.imu.size(), 6206u);  // MANIFEST: 6206 IMU messages at 40 Hz
  pipeline::OptimiseResult o;
  const pipeline::ComparisonTable table = Compare(drive, drive, &o);
  EXPECT_EQ(o.keyframe_stride, 8);
  EXPECT_EQ(o.mag_reweight.passes, 0);  // a matched calibration at 40 Hz
  // 155 s of circles: dead reckoning at 10, 30, 60 s and the final error (m, %).
  ExpectAtLeastAsGoodAsClosedForm(table, "patel", 16);
  ExpectLateralAccelFitsTheData(o, "patel");
}

TEST(LowRate, AmpomahCirclesAtLeastAsGoodAsClosedForm) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const Drive drive = LoadDrive({imu, gnss}, LoadOptions{});
  ASSERT_EQ(drive.imu.size(), 6982u);  // MANIFEST: 6982 rows at 40 Hz
  pipeline::OptimiseResult o;
  const pipeline::ComparisonTable table = Compare(drive, drive, &o);
  EXPECT_EQ(o.mag_reweight.passes, 0);
  ExpectAtLeastAsGoodAsClosedForm(table, "ampomah", 16);
  ExpectLateralAccelFitsTheData(o, "ampomah");
}

}  // namespace
}  // namespace nav::solvers
