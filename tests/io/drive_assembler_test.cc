// Each real-log rule of the assembler on small hand-built tables (GIVEN a table with the quirk,
// WHEN assembled, THEN the rule's decision, warning and counts).
#include "nav/io/assembly/drive_assembler.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/core/units.h"
#include "nav/io/assembly/clock_choice.h"
#include "nav/io/assembly/load.h"
#include "nav/io/text/nmea.h"

namespace nav {
namespace {

constexpr TimeNs kT0 = 1678937272 * kNanosPerSecond;  // 2023-03-16, as ampomah-i

Column& Numbers(MessageTable& table, const std::string& name) {
  table.columns.push_back({name, Column::Kind::kNumber, {}, {}});
  return table.columns.back();
}

Column& Texts(MessageTable& table, const std::string& name) {
  table.columns.push_back({name, Column::Kind::kText, {}, {}});
  return table.columns.back();
}

struct ImuSpec {
  int n = 400;
  double rate_hz = 40.0;
  double mag_scale = 1.0;   // decoded mag = gauss * mag_scale
  double gyro_scale = 1.0;  // decoded gyro = rad/s * gyro_scale
  bool sentence = true;
  bool decoded = true;
  bool record_bunched = false;
};

// A lab4_driver/Vectornav-like table: outer header stamp, decoded Imu + MagneticField, $VNYMR.
MessageTable ImuTable(const ImuSpec& spec) {
  MessageTable table;
  table.source_file = "imu.csv";
  table.topic = "/imu";
  table.message_type = "lab4_driver/Vectornav";
  std::vector<std::vector<double>> values(11);
  std::vector<std::string> sentences;
  for (int i = 0; i < spec.n; ++i) {
    const TimeNs t = kT0 + SecondsToNanos(i / spec.rate_hz);
    // Record time: the header time plus latency; bunched = delivered in bursts of ~43 ms.
    const TimeNs record = spec.record_bunched
                              ? kT0 + SecondsToNanos(0.043 * std::floor(i / (0.043 * spec.rate_hz)))
                              : t + 3'000'000;
    table.record_time_ns.push_back(record);
    VnymrSentence s;
    s.yaw_deg = std::fmod(10.0 + 17.19 * i / spec.rate_hz, 360.0) - 180.0;  // 0.3 rad/s turning
    s.pitch_deg = 1.5;
    s.roll_deg = -0.5;
    const double mag[3] = {0.2 + 0.01 * std::sin(i * 0.1), 0.05, 0.5};
    const double accel[3] = {0.1, 0.2 + 0.01 * i / spec.n, -9.8};
    const double gyro[3] = {0.01, -0.02, 0.3};
    for (int k = 0; k < 3; ++k) {
      s.mag_gauss[k] = mag[k];
      s.accel_mps2[k] = accel[k];
      s.gyro_radps[k] = gyro[k];
    }
    values[0].push_back(static_cast<double>(t / kNanosPerSecond));
    values[1].push_back(static_cast<double>(t % kNanosPerSecond));
    for (int k = 0; k < 3; ++k) {
      values[2 + k].push_back(accel[k]);
      values[5 + k].push_back(gyro[k] * spec.gyro_scale);
      values[8 + k].push_back(mag[k] * spec.mag_scale);
    }
    sentences.push_back(FormatVnymr(s) + "\r\n");
  }
  const char* names[11] = {
      "header.stamp.secs",          "header.stamp.nsecs",        "imu.linear_acceleration.x",
      "imu.linear_acceleration.y",  "imu.linear_acceleration.z", "imu.angular_velocity.x",
      "imu.angular_velocity.y",     "imu.angular_velocity.z",    "mag_field.magnetic_field.x",
      "mag_field.magnetic_field.y", "mag_field.magnetic_field.z"};
  for (int c = 0; c < 11; ++c) {
    if (!spec.decoded && c >= 2) break;
    Numbers(table, names[c]).numbers = values[c];
  }
  if (spec.sentence) Texts(table, "VNYMR").texts = sentences;
  return table;
}

// A lab4_driver/gps_msg-like table at 1 Hz with the GPS header in seconds since UTC midnight.
MessageTable GpsTable(int n, TimeNs t0 = kT0) {
  MessageTable table;
  table.source_file = "gps.csv";
  table.topic = "/gps";
  table.message_type = "lab4_driver/gps_msg";
  std::vector<double> secs, nsecs, lat, lon, alt, hdop;
  for (int i = 0; i < n; ++i) {
    const TimeNs t = t0 + i * kNanosPerSecond + 80'000'000;
    table.record_time_ns.push_back(t);
    secs.push_back(static_cast<double>((t / kNanosPerSecond) % 86400));
    nsecs.push_back(0.0);
    lat.push_back(42.336946 + 1e-5 * i);
    lon.push_back(-71.089605 + 1e-5 * i);
    alt.push_back(13.9);
    hdop.push_back(1.2);
  }
  Numbers(table, "Header.stamp.secs").numbers = secs;
  Numbers(table, "Header.stamp.nsecs").numbers = nsecs;
  Numbers(table, "Latitude").numbers = lat;
  Numbers(table, "Longitude").numbers = lon;
  Numbers(table, "Altitude").numbers = alt;
  Numbers(table, "HDOP").numbers = hdop;
  return table;
}

LogContents Contents(std::vector<MessageTable> tables) {
  LogContents contents;
  contents.files = {"test"};
  contents.format = "test";
  contents.tables = std::move(tables);
  return contents;
}

std::string WarningText(const Drive& drive, const std::string& code) {
  for (const Warning& w : drive.metadata.warnings) {
    if (w.code == code) return w.message;
  }
  return "";
}

TEST(DriveAssembler, MagnetometerInGaussIsDetectedFromTheSentenceAndConvertedToTesla) {
  const Drive drive = AssembleDrive(Contents({ImuTable({})}), {});
  EXPECT_EQ(drive.metadata.mag_unit_detected, "gauss");
  EXPECT_TRUE(drive.metadata.HasWarning("mag-unit-gauss"));
  ASSERT_EQ(drive.imu.size(), 400u);
  // 0.5 G down in FRD is 5e-5 T up in the vehicle frame.
  EXPECT_NEAR(drive.imu.samples[0].mag_tesla.z(), -0.5e-4, 1e-9);
}

TEST(DriveAssembler, MagnetometerUnitFromMagnitudeTeslaGaussMicrotesla) {
  for (const auto& [scale, unit] : std::vector<std::pair<double, std::string>>{
           {1e-4, "tesla"}, {1.0, "gauss"}, {100.0, "microtesla"}}) {
    ImuSpec spec;
    spec.sentence = false;
    spec.mag_scale = scale;
    const Drive drive = AssembleDrive(Contents({ImuTable(spec)}), {});
    EXPECT_EQ(drive.metadata.mag_unit_detected, unit) << "scale " << scale;
    EXPECT_NEAR(drive.imu.samples[0].mag_tesla.z(), -0.5e-4, 1e-9) << unit;
  }
  EXPECT_EQ(MagUnitFromMagnitude(42.0).unit, "microtesla");
  EXPECT_EQ(MagUnitFromMagnitude(4.4e-5).unit, "tesla");
  EXPECT_EQ(MagUnitFromMagnitude(0.74).unit, "gauss");
  EXPECT_EQ(MagUnitFromMagnitude(1e3).warning, "mag-unit-unknown");
}

TEST(DriveAssembler, NsecsHoldingSecondsRejectsThatStampAndNamesTheQuirk) {
  // GIVEN ampomah-i's inner imu.header whose nsecs holds the seconds value.
  MessageTable table = ImuTable({});
  std::vector<double> secs = table.Find("header.stamp.secs")->numbers;
  Numbers(table, "imu.header.stamp.secs").numbers = secs;
  Numbers(table, "imu.header.stamp.nsecs").numbers = secs;
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.metadata.imu.clock, "header.stamp");
  EXPECT_NE(
      drive.metadata.imu.clock_reason.find("imu.header.stamp: its nsecs field holds 1678937272"),
      std::string::npos)
      << drive.metadata.imu.clock_reason;
  EXPECT_EQ(NsecsHoldsSeconds({5e8, 1678937272.0}).empty(), false);
  EXPECT_EQ(NsecsHoldsSeconds({5e8, 9.99e8}), "");
}

TEST(DriveAssembler, GpsHeaderInSecondsSinceMidnightFallsBackToRecordTime) {
  const Drive drive = AssembleDrive(Contents({GpsTable(30)}), {});
  EXPECT_EQ(drive.metadata.gps.clock, "record time");
  EXPECT_NE(drive.metadata.gps.clock_reason.find("seconds since UTC midnight"), std::string::npos)
      << drive.metadata.gps.clock_reason;
  ASSERT_EQ(drive.gps.size(), 30u);
  EXPECT_EQ(drive.gps.fixes[0].time_ns, kT0 + 80'000'000);
  EXPECT_NEAR(drive.metadata.gps.rate_hz, 1.0, 1e-9);
}

TEST(DriveAssembler, UtcFieldOneDayOffIsRejected) {
  MessageTable table = GpsTable(20);
  std::vector<double> utc;
  for (TimeNs t : table.record_time_ns) utc.push_back(std::floor(NanosToSeconds(t)) - 86400.0);
  Numbers(table, "UTC").numbers = utc;
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.metadata.gps.clock, "record time");
  EXPECT_NE(drive.metadata.gps.clock_reason.find("-86400 s (-1.00 days) off the record time"),
            std::string::npos)
      << drive.metadata.gps.clock_reason;
}

// The ROS2 GPS drivers (ramirez-adr's gps_driver_msgs/msg/GpsMsg) store `string utc`: hhmmss.ss
// as text is the same time-of-day clock as the numeric hhmmss UTC and GGA's time field.
TEST(DriveAssembler, UtcFieldAsTextIsATimeOfDayClock) {
  // GIVEN a GPS table whose header is seconds since midnight and whose record time alternates
  // 0.6 s / 1.4 s steps (irregular), with a text utc of each fix's time of day; four cells
  // cannot be a time (not a number, minute 61, hour 24, empty).
  MessageTable table = GpsTable(20);
  std::vector<std::string> utc;
  for (std::size_t i = 0; i < table.record_time_ns.size(); ++i) {
    const double tod = NanosToSeconds(table.record_time_ns[i] % (86400 * kNanosPerSecond));
    char text[32];
    std::snprintf(text, sizeof(text), "%09.2f",
                  std::floor(tod / 3600) * 10000 + std::floor(std::fmod(tod, 3600) / 60) * 100 +
                      std::fmod(tod, 60));
    utc.push_back(text);
    if (i % 2 == 1) table.record_time_ns[i] -= 400'000'000;
  }
  utc[3] = "n/a";
  utc[5] = "036137.00";
  utc[7] = "246137.00";
  utc[9] = "";
  Texts(table, "utc").texts = utc;
  // WHEN assembled
  const Drive drive = AssembleDrive(Contents({table}), {});
  // THEN the regular utc text is the clock, dated by the record time; the rows without a time
  // of day are skipped and counted
  EXPECT_EQ(drive.metadata.gps.clock, "utc field") << drive.metadata.gps.clock_reason;
  ASSERT_EQ(drive.gps.size(), 16u);
  EXPECT_NEAR(static_cast<double>(drive.gps.fixes[0].time_ns - (kT0 + 80'000'000)), 0.0, 1e3);
  EXPECT_NEAR(static_cast<double>(drive.gps.fixes[3].time_ns - (kT0 + 4'080'000'000)), 0.0, 1e3);
  EXPECT_EQ(drive.metadata.skipped.Total(), 4u);
  EXPECT_EQ(drive.metadata.skipped.Count("gps: missing time stamp"), 4u);

  // GIVEN the text a day off as Unix seconds (ampomah-i's quirk, as nav simulate writes it in
  // ROS2), THEN it is rejected with the rule's code
  MessageTable day_off = GpsTable(20);
  std::vector<std::string> unix_text;
  for (TimeNs t : day_off.record_time_ns) {
    unix_text.push_back(std::to_string(NanosToSeconds(t) - 86400.0));
  }
  Texts(day_off, "utc").texts = unix_text;
  const Drive rejected = AssembleDrive(Contents({day_off}), {});
  EXPECT_EQ(rejected.metadata.gps.clock, "record time");
  EXPECT_TRUE(rejected.metadata.HasWarning("clock-off-by-days"));
  EXPECT_EQ(rejected.gps.size(), 20u);
}

TEST(Nmea, HhmmssAsANumberFollowsTheGgaTimeRule) {
  EXPECT_DOUBLE_EQ(SecondsOfDayFromHhmmss(184137.0), 18 * 3600 + 41 * 60 + 37.0);
  EXPECT_NEAR(SecondsOfDayFromHhmmss(235960.5), 86400.5, 1e-9);  // a leap second
  EXPECT_TRUE(std::isnan(SecondsOfDayFromHhmmss(186137.0)));     // minute 61
  EXPECT_TRUE(std::isnan(SecondsOfDayFromHhmmss(240000.0)));
  EXPECT_TRUE(std::isnan(SecondsOfDayFromHhmmss(-1.0)));
  EXPECT_TRUE(std::isnan(SecondsOfDayFromHhmmss(kNaN)));
}

TEST(DriveAssembler, BunchedRecordTimeLosesToCleanHeaderStamps) {
  ImuSpec spec;
  spec.record_bunched = true;
  const Drive drive = AssembleDrive(Contents({ImuTable(spec)}), {});
  EXPECT_EQ(drive.metadata.imu.clock, "header.stamp");
  EXPECT_NE(drive.metadata.imu.clock_reason.find("not record time: irregular intervals"),
            std::string::npos)
      << drive.metadata.imu.clock_reason;
  EXPECT_NEAR(drive.metadata.imu.rate_hz, 40.0, 1e-6);
}

// A topic recorded but never published, or whose messages a truncated file lost: its columns are
// there, no row is. It is no stream (before: "no usable clock; header.stamp: no row has a
// value", which hid both the GPS and the damage).
TEST(DriveAssembler, EmptyTopicIsNamedAndNotChosen) {
  ImuSpec none;
  none.n = 0;
  // GIVEN an empty /imu and a GPS stream, WHEN assembled, THEN the GPS is kept and the empty
  // topic named
  const Drive drive = AssembleDrive(Contents({ImuTable(none), GpsTable(20)}), {});
  EXPECT_TRUE(drive.imu.empty());
  EXPECT_EQ(drive.gps.size(), 20u);
  EXPECT_TRUE(drive.metadata.HasWarning("no-imu"));
  EXPECT_NE(WarningText(drive, "imu-topic-empty").find("/imu (lab4_driver/Vectornav)"),
            std::string::npos);
  EXPECT_FALSE(drive.metadata.HasWarning("table-ignored"));
  // An empty IMU topic beside a full one on another topic: the full one, without a choice warning
  MessageTable other = ImuTable({});
  other.topic = "/vectornav";
  const Drive two = AssembleDrive(Contents({ImuTable(none), other}), {});
  EXPECT_EQ(two.imu.size(), 400u);
  EXPECT_EQ(two.metadata.imu.topic, "/vectornav");
  EXPECT_FALSE(two.metadata.HasWarning("imu-several-topics"));
  // Asking for the empty topic says so
  LoadOptions options;
  options.imu_topic = "imu";
  EXPECT_NE(testing::ErrorOf([&] {
              AssembleDrive(Contents({ImuTable(none), GpsTable(5)}), options);
            }).find("--imu-topic 'imu' holds no messages"),
            std::string::npos);
  // Only empty topics, in a file the reader found damaged: the error says both
  MessageTable empty_gps = GpsTable(0);
  LogContents damaged = Contents({ImuTable(none), empty_gps});
  damaged.warnings.push_back({"corrupt-database", "test: SQLite3 could not read part of it"});
  damaged.skipped.Add("rosbag2-sqlite3: unreadable message rows", 3);
  const std::string error = testing::ErrorOf([&] { AssembleDrive(damaged, {}); });
  EXPECT_NE(error.find("/imu (lab4_driver/Vectornav) (no messages)"), std::string::npos) << error;
  EXPECT_NE(error.find("the reader reported: corrupt-database: test: SQLite3 could not read"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("3 skipped: rosbag2-sqlite3: unreadable message rows"), std::string::npos)
      << error;
}

// A CSV export that lost one column of a vector: the rows would all fail as non-finite, so the
// missing column is named (with the names it could have had).
TEST(DriveAssembler, MissingVectorColumnIsNamed) {
  for (const bool sentence : {false, true}) {
    SCOPED_TRACE(sentence ? "with $VNYMR" : "decoded fields only");
    ImuSpec spec;
    spec.sentence = sentence;
    MessageTable table = ImuTable(spec);
    table.columns.erase(
        std::find_if(table.columns.begin(), table.columns.end(),
                     [](const Column& c) { return c.name == "imu.linear_acceleration.z"; }));
    const Drive drive = AssembleDrive(Contents({table, GpsTable(10)}), {});
    const std::string warning = WarningText(drive, "imu-column-missing");
    EXPECT_NE(warning.find("accelerometer column(s) imu.linear_acceleration.x, "
                           "imu.linear_acceleration.y without accel.z (imu.linear_acceleration.z / "
                           "linear_acceleration.z / az / accel_z / acc_z / accel.z)"),
              std::string::npos)
        << warning;
    if (sentence) {
      EXPECT_NE(warning.find("the $VNYMR sentence gives the vector"), std::string::npos);
      EXPECT_EQ(drive.imu.size(), 400u);
    } else {
      EXPECT_NE(warning.find("no row has a complete vector"), std::string::npos);
      EXPECT_EQ(drive.metadata.skipped.Count("imu: non-finite field"), 400u);
    }
  }
}

TEST(DriveAssembler, StreamsThatDoNotOverlapNameBothRanges) {
  // GIVEN GPS an hour after the IMU (clocks that disagree), THEN both ranges are in the warning
  // (before: the GPS range printed as "0..0 s" and repeated at the end).
  const Drive drive =
      AssembleDrive(Contents({ImuTable({}), GpsTable(20, kT0 + 3600 * kNanosPerSecond)}), {});
  EXPECT_NE(WarningText(drive, "streams-do-not-overlap")
                .find("the IMU (1678937272..1678937282 s) and GPS (1678940872..1678940891 s) time "
                      "ranges do not overlap"),
            std::string::npos)
      << WarningText(drive, "streams-do-not-overlap");
}

TEST(DriveAssembler, ForcedRecordClockIsUsed) {
  LoadOptions options;
  options.imu_clock = "record";
  const Drive drive = AssembleDrive(Contents({ImuTable({})}), options);
  EXPECT_EQ(drive.metadata.imu.clock, "record time");
  EXPECT_EQ(drive.imu.samples[0].time_ns, kT0 + 3'000'000);
  options.imu_clock = "sundial";
  EXPECT_THROW(AssembleDrive(Contents({ImuTable({})}), options), Error);
}

TEST(DriveAssembler, LongPauseSplitsSegmentsAndOneHertzWarnsLoudly) {
  // GIVEN ramirez-adr's circles: a 1 Hz IMU, two recording runs 4797 s apart.
  ImuSpec spec;
  spec.rate_hz = 1.0;
  spec.n = 40;
  MessageTable table = ImuTable(spec);
  for (std::size_t i = 20; i < table.record_time_ns.size(); ++i) {
    table.record_time_ns[i] += 4797 * kNanosPerSecond;
    table.Find("header.stamp.secs")->numbers[i] += 4797;
  }
  const Drive drive = AssembleDrive(Contents({table}), {});
  ASSERT_EQ(drive.metadata.segments.size(), 2u);
  EXPECT_NEAR(
      NanosToSeconds(drive.metadata.segments[1].start_ns - drive.metadata.segments[0].end_ns),
      4798.0, 1e-6);
  EXPECT_TRUE(drive.metadata.HasWarning("recording-segments"));
  EXPECT_TRUE(drive.metadata.HasWarning("imu-low-rate"));
  EXPECT_NE(WarningText(drive, "imu-low-rate").find("gyro integration"), std::string::npos);
  ASSERT_EQ(drive.metadata.imu.gaps.size(), 1u);
  EXPECT_NEAR(drive.metadata.imu.gaps[0].duration_s(), 4798.0, 1e-6);
}

TEST(DriveAssembler, BackwardsAndDuplicateTimesAreSkippedAndCounted) {
  MessageTable table = ImuTable({});
  std::vector<double>& secs = table.Find("header.stamp.secs")->numbers;
  std::vector<double>& nsecs = table.Find("header.stamp.nsecs")->numbers;
  nsecs[11] = nsecs[10];    // duplicate of row 10
  secs[12] = secs[12] - 1;  // 1 s backwards
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.metadata.skipped.Count("imu: duplicate time stamp"), 1u);
  EXPECT_EQ(drive.metadata.skipped.Count("imu: time going backwards"), 1u);
  EXPECT_EQ(drive.imu.size(), 398u);
  EXPECT_TRUE(drive.metadata.HasWarning("records-skipped"));
}

TEST(DriveAssembler, TimelineFilterSkipsASingleSpikeNotTheRest) {
  const TimelineFilter filter = FilterTimeline({10, 20, 1000, 30, 40});
  EXPECT_EQ(filter.kept, (std::vector<std::size_t>{0, 1, 3, 4}));
  EXPECT_EQ(filter.skipped.Count("time spike"), 1u);
}

TEST(DriveAssembler, NonFiniteRowsAreSkippedAndCounted) {
  ImuSpec spec;
  spec.sentence = false;
  MessageTable table = ImuTable(spec);
  table.Find("imu.angular_velocity.y")->numbers[5] = kNaN;
  table.Find("imu.linear_acceleration.x")->numbers[7] = INFINITY;
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.metadata.skipped.Count("imu: non-finite field"), 2u);
  EXPECT_EQ(drive.imu.size(), 398u);
}

TEST(DriveAssembler, FixQualityZeroIsSkippedAndRepeatedFixesAreReported) {
  MessageTable table = GpsTable(10);
  Numbers(table, "fix_quality").numbers = {1, 1, 0, 0, 1, 1, 1, 1, 1, 1};
  table.Find("Latitude")->numbers[6] = table.Find("Latitude")->numbers[5];
  table.Find("Longitude")->numbers[6] = table.Find("Longitude")->numbers[5];
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.metadata.skipped.Count("gps: fix quality 0"), 2u);
  EXPECT_EQ(drive.gps.size(), 8u);
  EXPECT_NE(WarningText(drive, "gps-repeated-fix").find("1 fixes repeat"), std::string::npos);
}

TEST(DriveAssembler, UtmIsComputedAndTheLogsUtmIsCrossChecked) {
  MessageTable table = GpsTable(5);
  Numbers(table, "UTM_easting").numbers = {327856.23, 327857.1, 327858.0, 0.0, 327859.7};
  Numbers(table, "UTM_northing").numbers = {4689302.69, 4689303.8, 4689304.9, 0.0, 4689307.1};
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_NEAR(drive.gps.fixes[0].utm_easting_m, 327856.23, 0.05);
  EXPECT_EQ(drive.gps.fixes[0].utm_zone, 19);
  EXPECT_TRUE(drive.metadata.HasWarning("gps-utm-mismatch"));
}

TEST(DriveAssembler, GyroInDegreesPerSecondIsDetectedAndConverted) {
  ImuSpec spec;
  spec.sentence = false;
  spec.gyro_scale = kRadToDeg * 40.0;  // turning at 12 rad/s worth of deg/s: unmistakable
  const Drive drive = AssembleDrive(Contents({ImuTable(spec)}), {});
  EXPECT_EQ(drive.metadata.gyro_unit_detected, "deg/s");
  EXPECT_TRUE(drive.metadata.HasWarning("gyro-deg-per-s"));
  EXPECT_NEAR(drive.imu.samples[0].gyro_radps.z(), -0.3 * 40.0, 1e-9);
}

TEST(DriveAssembler, GyroConvertedTwiceIsDetectedFromTheSentenceAndRepaired) {
  ImuSpec spec;
  spec.gyro_scale = kDegToRad;
  const Drive drive = AssembleDrive(Contents({ImuTable(spec)}), {});
  EXPECT_EQ(drive.metadata.gyro_unit_detected, "rad/s-twice");
  EXPECT_TRUE(drive.metadata.HasWarning("gyro-rad-twice"));
  EXPECT_NEAR(drive.imu.samples[0].gyro_radps.z(), -0.3, 1e-9);
  EXPECT_FALSE(drive.metadata.HasWarning("imu-sentence-mismatch"));
}

TEST(DriveAssembler, GyroConvertedTwiceIsDetectedFromTheOnboardHeadingRate) {
  // The heading turns at 0.3 rad/s clockwise; the gyro says 0.3 * pi/180.
  std::vector<double> down, heading;
  std::vector<TimeNs> times;
  for (int i = 0; i < 200; ++i) {
    down.push_back(0.3 * kDegToRad);
    heading.push_back(WrapAngle(0.3 * i * 0.025));
    times.push_back(kT0 + TimeNs{i} * 25000000);
  }
  EXPECT_EQ(GyroUnitFromHeadingRate(down, heading, times).unit, "rad/s-twice");
  for (double& g : down) g = 0.3;
  EXPECT_EQ(GyroUnitFromHeadingRate(down, heading, times).unit, "rad/s");
}

TEST(DriveAssembler, GyroConvertedTwiceIsSuspectedFromTheQuaternionHeading) {
  // GIVEN standard sensor_msgs/Imu rows (no sentence) whose gyro is pi/180 too small, while the
  // orientation quaternion turns at 0.3 rad/s.
  const Drive reference = [] {
    ImuSpec spec;
    spec.sentence = false;
    return AssembleDrive(Contents({ImuTable(spec)}), {});
  }();
  ImuSpec spec;
  spec.sentence = false;
  spec.gyro_scale = kDegToRad;
  MessageTable table = ImuTable(spec);
  std::vector<double> qx, qy, qz, qw;
  for (int i = 0; i < spec.n; ++i) {
    const double yaw = 0.3 * i / spec.rate_hz;  // clockwise heading, z-y-x with zero pitch/roll
    qx.push_back(0.0);
    qy.push_back(0.0);
    qz.push_back(std::sin(yaw / 2));
    qw.push_back(std::cos(yaw / 2));
  }
  Numbers(table, "imu.orientation.x").numbers = qx;
  Numbers(table, "imu.orientation.y").numbers = qy;
  Numbers(table, "imu.orientation.z").numbers = qz;
  Numbers(table, "imu.orientation.w").numbers = qw;
  const Drive drive = AssembleDrive(Contents({table}), {});
  // THEN it is reported but not changed (the quaternion may be the scaled one), and
  // --gyro-unit rad/s-twice repairs it.
  EXPECT_EQ(drive.metadata.gyro_unit_detected, "rad/s");
  EXPECT_TRUE(drive.metadata.HasWarning("gyro-scale-suspected"));
  EXPECT_TRUE(drive.metadata.HasWarning("onboard-from-quaternion"));
  LoadOptions options;
  options.gyro_unit = "rad/s-twice";
  const Drive repaired = AssembleDrive(Contents({table}), options);
  EXPECT_NEAR(repaired.imu.samples[3].gyro_radps.z(), reference.imu.samples[3].gyro_radps.z(),
              1e-9);
}

TEST(DriveAssembler, TinyGyroWhileMovingIsSuspected) {
  std::vector<double> gyro(1000, 0.003), accel;
  for (int i = 0; i < 1000; ++i) accel.push_back(std::sin(i * 0.05) * 2.0);
  EXPECT_EQ(GyroUnitFromMagnitude(gyro, accel).warning, "gyro-rad-twice-suspected");
}

TEST(DriveAssembler, BackwardMountingFlipsForwardAxisAndHeading) {
  LoadOptions options;
  options.mounting = SensorMounting::kBackwardFrd;
  const Drive drive = AssembleDrive(Contents({ImuTable({})}), options);
  const ImuSample& s = drive.imu.samples[0];
  EXPECT_NEAR(s.accel_mps2.x(), -0.1, 1e-12);  // sensor x points to the rear
  EXPECT_NEAR(s.accel_mps2.z(), 9.8, 1e-12);
  // Heading of the sentence: -170 deg (sensor) -> the car faces +10 deg: yaw_enu = 80 deg.
  EXPECT_NEAR(s.onboard.yaw_enu_rad, 80.0 * kDegToRad, 1e-9);
  EXPECT_EQ(drive.metadata.mounting, SensorMounting::kBackwardFrd);
}

TEST(DriveAssembler, SentenceOnlyTableIsFilledFromTheSentences) {
  ImuSpec spec;
  spec.decoded = false;
  MessageTable table = ImuTable(spec);
  table.Find("VNYMR")->texts[3] = "$VNYMR,+016.479,+002.878*00";  // truncated: skipped, counted
  const Drive drive = AssembleDrive(Contents({table}), {});
  ASSERT_EQ(drive.imu.size(), 399u);
  EXPECT_EQ(drive.imu.raw_sentences.size(), 399u);
  EXPECT_NEAR(drive.imu.samples[0].accel_mps2.z(), 9.8, 1e-9);
  EXPECT_NEAR(drive.imu.samples[0].gyro_radps.z(), -0.3, 1e-9);
  EXPECT_NEAR(drive.imu.samples[0].mag_tesla.x(), 0.2e-4, 1e-8);
  EXPECT_EQ(drive.metadata.skipped.Total(), 1u);
}

TEST(DriveAssembler, GgaOnlyTableGivesFixesDatedByTheRecordTime) {
  MessageTable table;
  table.source_file = "gps.txt";
  std::vector<std::string> texts;
  for (int i = 0; i < 5; ++i) {
    GgaSentence gga;
    gga.utc_time_of_day_s = 3 * 3600 + 27 * 60 + 53 + i;
    gga.latitude_deg = 42.336946;
    gga.longitude_deg = -71.089605 + 1e-5 * i;
    gga.fix_quality = i == 2 ? 0 : 2;
    gga.satellites = 12;
    gga.hdop = 1.18;
    gga.altitude_m = 13.9;
    texts.push_back(FormatGpgga(gga));
    table.record_time_ns.push_back(kT0 + SecondsToNanos(1.08 + i));
  }
  Texts(table, "sentence").texts = texts;
  const Drive drive = AssembleDrive(Contents({table}), {});
  ASSERT_EQ(drive.gps.size(), 4u);
  EXPECT_EQ(drive.metadata.skipped.Count("gps: fix quality 0"), 1u);
  EXPECT_EQ(drive.gps.fixes[0].satellites, 12);
  EXPECT_EQ(drive.gps.raw_sentences.size(), 4u);
  EXPECT_NEAR(drive.gps.fixes[0].hdop, 1.18, 1e-9);
}

TEST(DriveAssembler, DecodedFieldsThatDisagreeWithTheSentenceAreReported) {
  MessageTable table = ImuTable({});
  for (int i = 0; i < 7; ++i) table.Find("imu.linear_acceleration.x")->numbers[i] += 0.5;
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_NE(WarningText(drive, "imu-sentence-mismatch").find("accel differs in 7"),
            std::string::npos)
      << WarningText(drive, "imu-sentence-mismatch");
}

TEST(DriveAssembler, SeparateImuAndGpsTablesMergeIntoOneDrive) {
  const Drive drive = AssembleDrive(Contents({ImuTable({}), GpsTable(10)}), {});
  EXPECT_EQ(drive.imu.size(), 400u);
  EXPECT_EQ(drive.gps.size(), 10u);
  EXPECT_EQ(drive.metadata.segments.size(), 1u);
  EXPECT_FALSE(drive.metadata.HasWarning("streams-do-not-overlap"));
}

TEST(DriveAssembler, SeparateMagneticFieldTopicIsMergedByTime) {
  ImuSpec spec;
  spec.sentence = false;
  MessageTable imu = ImuTable(spec);
  MessageTable mag;
  mag.topic = "/imu/mag";
  mag.message_type = "sensor_msgs/MagneticField";
  for (const char* name :
       {"mag_field.magnetic_field.x", "mag_field.magnetic_field.y", "mag_field.magnetic_field.z"}) {
    Column* column = imu.Find(name);
    const std::string short_name = std::string(name).substr(10);
    Numbers(mag, short_name).numbers = column->numbers;
    for (double& v : mag.columns.back().numbers) v *= 1e-4;  // tesla, as the type says
  }
  mag.columns.push_back(*imu.Find("header.stamp.secs"));
  mag.columns.push_back(*imu.Find("header.stamp.nsecs"));
  imu.columns.erase(imu.columns.begin() + 8, imu.columns.begin() + 11);
  const Drive drive = AssembleDrive(Contents({imu, mag}), {});
  EXPECT_TRUE(drive.metadata.HasWarning("mag-separate-topic"));
  ASSERT_EQ(drive.imu.size(), 400u);
  EXPECT_NEAR(drive.imu.samples[10].mag_tesla.z(), -0.5e-4, 1e-9);
}

TEST(DriveAssembler, QuaternionMadeFromDegreesIsIgnored) {
  // GIVEN ampomah-i's first row: quaternion_from_euler(yaw, pitch, roll) fed degrees.
  const Eigen::Vector4d q(0.345820511707522, -0.1849315559033401, -0.6974618898637527,
                          0.5997961366174346);
  EXPECT_TRUE(QuaternionFromDegreesAsRadians(q, 16.479, 2.878, 1.528));
  EXPECT_FALSE(QuaternionFromDegreesAsRadians(q, 16.0, 2.878, 1.528));
}

TEST(DriveAssembler, TableWithoutNavigationDataIsAClearError) {
  MessageTable table;
  table.topic = "/rosout";
  Numbers(table, "level").numbers = {1, 2};
  try {
    AssembleDrive(Contents({table}), {});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("no IMU or GPS stream"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("/rosout"), std::string::npos);
  }
}

TEST(DriveAssembler, UnknownTopicOptionNamesTheTopicsAvailable) {
  LoadOptions options;
  options.imu_topic = "/vectornav";
  try {
    AssembleDrive(Contents({ImuTable({})}), options);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("/imu (lab4_driver/Vectornav)"), std::string::npos);
  }
  options.imu_topic = "imu";  // with or without the leading '/'
  EXPECT_EQ(AssembleDrive(Contents({ImuTable({})}), options).imu.size(), 400u);
}

TEST(DriveAssembler, TablesWithoutNavigationDataAreNamedAndForeignSentencesCounted) {
  MessageTable rosout;
  rosout.topic = "/rosout";
  rosout.message_type = "rosgraph_msgs/Log";
  Numbers(rosout, "level").numbers = {1, 2};
  ImuSpec spec;
  spec.decoded = false;
  MessageTable sentences = ImuTable(spec);
  sentences.Find("VNYMR")->texts[5] =
      "$GPRMC,032753.00,A,4220.21676,N,07105.37628,W,0.1,,160323,,,D*7B";
  const Drive drive = AssembleDrive(Contents({rosout, sentences}), {});
  EXPECT_NE(WarningText(drive, "table-ignored").find("/rosout (rosgraph_msgs/Log)"),
            std::string::npos);
  EXPECT_EQ(drive.metadata.skipped.Count("row without a $VNYMR or GGA sentence"), 1u);
  EXPECT_EQ(drive.imu.size(), 399u);
  LoadOptions options;
  options.imu_topic = "/rosout";
  EXPECT_THROW(AssembleDrive(Contents({rosout, sentences}), options), Error);
}

TEST(ClockChoice, WithoutAnyUnixClockTheMonotoneOneIsUsedLoudly) {
  // GIVEN a table whose only clock counts seconds from zero (e.g. a simulator).
  MessageTable table;
  table.topic = "/imu";
  std::vector<double> t, a, g;
  for (int i = 0; i < 100; ++i) {
    t.push_back(i * 0.025);
    a.push_back(-9.8);
    g.push_back(0.0);
  }
  Numbers(table, "t").numbers = t;
  for (const char* name : {"ax", "ay"}) Numbers(table, name).numbers = g;
  Numbers(table, "az").numbers = a;
  for (const char* name : {"gx", "gy", "gz"}) Numbers(table, name).numbers = g;
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.imu.size(), 100u);
  EXPECT_EQ(drive.metadata.imu.clock, "t");
  EXPECT_TRUE(drive.metadata.HasWarning("clock-not-unix-time-used"));
  EXPECT_NEAR(drive.metadata.imu.rate_hz, 40.0, 1e-6);
}

TEST(ClockChoice, TimeOfDayIsPlacedOnTheReferenceDay) {
  const TimeNs reference = kT0;  // 03:27:52 UTC
  EXPECT_EQ(TimeOfDayNear(3 * 3600 + 27 * 60 + 53, reference), kT0 + kNanosPerSecond);
  // Just before midnight while the reference is just after: the previous day.
  const TimeNs after_midnight =
      (kT0 / (86400 * kNanosPerSecond)) * 86400 * kNanosPerSecond + 10 * kNanosPerSecond;
  EXPECT_EQ(TimeOfDayNear(86395.0, after_midnight), after_midnight - 15 * kNanosPerSecond);
}

// A straight drive east, v = 5 + 4 cos(w t) m/s (period 20 s): 40 Hz accel x = dv/dt (sign
// `accel_sign`), 1 Hz GPS positions in UTM metres.
Drive SpeedSwingDrive(double accel_sign, double seconds) {
  Drive drive;
  const double w = 2.0 * kPi / 20.0;
  for (int i = 0; i < static_cast<int>(seconds * 40); ++i) {
    const double t = i / 40.0;
    ImuSample s;
    s.time_ns = kT0 + SecondsToNanos(t);
    s.accel_mps2 = {-accel_sign * 4.0 * w * std::sin(w * t), 0.0, 9.8};  // dv/dt
    drive.imu.samples.push_back(s);
  }
  for (int i = 0; i < static_cast<int>(seconds); ++i) {
    GpsFix f;
    f.time_ns = kT0 + SecondsToNanos(i);
    f.utm_easting_m = 5.0 * i + 4.0 * std::sin(w * i) / w;  // integral of 5 + 4 cos(w t)
    f.utm_northing_m = 4690000.0;
    drive.gps.fixes.push_back(f);
  }
  return drive;
}

TEST(DriveAssembler, SensorXPointingBackwardIsSuspectedFromTheGpsSpeedChanges) {
  const Drive forward = SpeedSwingDrive(1.0, 120.0);
  const UnitDecision ok = MountingFromSpeedChanges(forward.imu, forward.gps);
  EXPECT_EQ(ok.unit, "forward") << ok.reason;
  EXPECT_EQ(ok.warning, "");
  const Drive backward = SpeedSwingDrive(-1.0, 120.0);
  const UnitDecision reversed = MountingFromSpeedChanges(backward.imu, backward.gps);
  EXPECT_EQ(reversed.unit, "reversed") << reversed.reason;
  EXPECT_EQ(reversed.warning, "mounting-backward-suspected");
  EXPECT_NE(reversed.reason.find("--mounting backward"), std::string::npos) << reversed.reason;
  // Too short to decide: no verdict, no warning.
  const Drive brief = SpeedSwingDrive(-1.0, 12.0);
  EXPECT_EQ(MountingFromSpeedChanges(brief.imu, brief.gps).unit, "");
}

TEST(DriveAssembler, SentencesWithoutChecksumOrAsBytesReprAreParsedAndSaidSo) {
  MessageTable table = ImuTable({});
  std::vector<std::string>& texts = table.Find("VNYMR")->texts;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    std::string sentence = texts[i].substr(0, texts[i].find('*'));
    if (i % 2 == 0) texts[i] = sentence;                     // no checksum
    if (i % 4 == 1) texts[i] = "b'" + texts[i] + "\\r\\n'";  // a bytes repr
  }
  const Drive drive = AssembleDrive(Contents({table}), {});
  EXPECT_EQ(drive.imu.size(), texts.size());
  EXPECT_EQ(drive.metadata.skipped.Total(), 0u);
  EXPECT_FALSE(drive.metadata.HasWarning("imu-sentence-unparsed"));
  std::string no_checksum, bytes_repr;
  for (const Warning& w : drive.metadata.warnings) {
    if (w.code == "imu-sentence-no-checksum") no_checksum = w.message;
    if (w.code == "imu-sentence-bytes-repr") bytes_repr = w.message;
  }
  EXPECT_NE(no_checksum.find("200 of 400 $VNYMR"), std::string::npos) << no_checksum;
  EXPECT_NE(bytes_repr.find("100 of 400 $VNYMR"), std::string::npos) << bytes_repr;
}

}  // namespace
}  // namespace nav
