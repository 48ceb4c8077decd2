// The closed-form pipeline on the shared real recordings (skipped where ../shared is absent).
// Numbers asserted are the MANIFEST.md figures of each dataset plus what the calibration must do.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/closed_form/pipeline.h"
#include "nav/io/assembly/load.h"
#include "nav/metrics/closed_form_metrics.h"

namespace nav::closed_form {
namespace {

TEST(RealDataTest, AmpomahCirclesCalibrationReducesTheFieldVariation) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  NAV_REQUIRE_SHARED(drive_gnss, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  const Drive circles = LoadDrive({imu, gnss}, LoadOptions{});
  // MANIFEST: circles IMU 6982 rows at 40.0 Hz, GPS 175 fixes; the driving IMU is missing.
  ASSERT_EQ(circles.imu.size(), 6982u);
  EXPECT_EQ(circles.gps.size(), 175u);
  const Drive drive = LoadDrive({drive_gnss}, LoadOptions{});
  EXPECT_EQ(drive.imu.size(), 0u);
  EXPECT_EQ(drive.gps.size(), 868u);

  ClosedFormResult result;
  ClosedFormPipeline(ClosedFormOptions{}).Run(&circles, drive, &result);
  EXPECT_TRUE(result.calibrated);
  EXPECT_TRUE(result.HasWarning("no-drive-imu"));
  const metrics::MetricsTable table =
      metrics::EvaluateClosedForm(result, metrics::ClosedFormMetricsOptions{});
  const double raw = table.Get("magnetometer", "circles_cv", "raw");
  const double hard = table.Get("magnetometer", "circles_cv", "hard_iron");
  const double calibrated = table.Get("magnetometer", "circles_cv", "calibrated");
  // The raw circle is far off centre (hard iron dominates); the calibration rounds it.
  EXPECT_GT(raw, 0.3);
  EXPECT_LT(hard, 0.5 * raw);
  EXPECT_LT(calibrated, raw);
  EXPECT_LT(table.Get("magnetometer", "circles_heading_rms_vs_gyro", "calibrated"),
            table.Get("magnetometer", "circles_heading_rms_vs_gyro", "raw"));
  // The report's sigma rule: the smallest distance is one noisy sample, so sigma overshoots and
  // the "calibrated" circle is less round than the hard-iron-only one (docs/closed-form.md).
  EXPECT_GT(result.calibration.soft_iron.sigma, 1.5);
  EXPECT_GT(calibrated, hard);
  // The field magnitude is Earth-like once the hard iron is removed (|B_h| ~ 20 uT in Boston).
  EXPECT_GT(result.calibration.soft_iron.major_radius_tesla, 15e-6);
  EXPECT_LT(result.calibration.soft_iron.major_radius_tesla, 40e-6);
}

TEST(RealDataTest, AmpomahCirclesAsADriveRunsEveryStep) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const Drive circles = LoadDrive({imu, gnss}, LoadOptions{});
  ClosedFormResult result;
  ClosedFormPipeline(ClosedFormOptions{}).Run(&circles, circles, &result);
  EXPECT_FALSE(result.HasWarning("imu-low-rate"));
  EXPECT_NEAR(result.imu_rate_hz, 40.0, 0.1);
  const metrics::MetricsTable table =
      metrics::EvaluateClosedForm(result, metrics::ClosedFormMetricsOptions{});
  // Slow circles (about 3 m/s): the gyro and the filter follow the GPS course within degrees.
  EXPECT_GT(table.Get("heading", "count", "gyro"), 10.0);
  EXPECT_LT(table.Get("heading", "rms", "gyro"), 10.0);
  EXPECT_LT(table.Get("heading", "rms", "complementary"), 10.0);
  EXPECT_LT(table.Get("heading", "rms", "mag_calibrated"), table.Get("heading", "rms", "mag_raw"));
  EXPECT_TRUE(result.dead_reckoning.aligned);
}

TEST(RealDataTest, RamirezOneHertzImuCompletesAndWarns) {
  NAV_REQUIRE_SHARED(circles_dir, "ramirez-adr/LAB4/src/data/data_going_in_circles");
  NAV_REQUIRE_SHARED(drive_dir, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg_dir, "ramirez-adr/msg");  // the custom .msg definitions (no table)
  LoadOptions load;
  load.msg_paths = {msg_dir};
  const Drive circles = LoadDrive({circles_dir}, load);
  const Drive drive = LoadDrive({drive_dir}, load);
  // MANIFEST: driving bag 1258 IMU messages at 1.0 Hz, 1255 GPS fixes.
  EXPECT_EQ(drive.imu.size(), 1258u);
  EXPECT_EQ(drive.gps.size(), 1255u);
  ClosedFormResult result;
  ClosedFormPipeline(ClosedFormOptions{}).Run(&circles, drive, &result);
  EXPECT_TRUE(result.HasWarning("imu-low-rate"));
  EXPECT_NEAR(result.imu_rate_hz, 1.0, 0.01);
  EXPECT_TRUE(result.calibrated);
  EXPECT_EQ(result.dead_reckoning.east_aligned_m.size(), drive.imu.size());
  const metrics::MetricsTable table =
      metrics::EvaluateClosedForm(result, metrics::ClosedFormMetricsOptions{});
  EXPECT_LT(table.Get("magnetometer", "circles_cv", "calibrated"),
            table.Get("magnetometer", "circles_cv", "raw"));
}

}  // namespace
}  // namespace nav::closed_form
