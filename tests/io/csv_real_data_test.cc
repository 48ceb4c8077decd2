// ReadCsvFile on the real bagpy exports of ../shared (numbers from their MANIFEST.md); skipped
// with a message where ../shared is absent.
#include <string>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/nmea.h"
#include "nav/io/text/text_fields.h"

namespace nav {
namespace {

using testing::ColumnNamed;

// The first raw sentence of ampomah-i's circles imu.csv.
constexpr const char* kFirstCirclesSentence =
    "$VNYMR,+016.479,+002.878,+001.528,+00.2457,+00.0148,+00.5023,+00.471,-00.248,-09.751,"
    "+00.000720,+00.001521,-00.000014*62";

TEST(CsvRealData, AmpomahCirclesImu) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  const LogContents contents = ReadCsvFile(path);
  EXPECT_EQ(contents.format, "bagpy-csv");
  ASSERT_EQ(contents.tables.size(), 1u);
  const MessageTable& table = contents.tables[0];
  EXPECT_EQ(table.topic, "imu");
  ASSERT_EQ(table.size(), 6982u);
  EXPECT_EQ(contents.skipped.Total(), 0u);
  // Header: Time + 30 columns, in file order; the four 9-element covariance tuples expand to
  // name[0]..name[8]: 30 - 4 + 36 = 62 columns.
  ASSERT_EQ(table.columns.size(), 62u);
  EXPECT_EQ(table.columns[0].name, "header.seq");
  EXPECT_EQ(table.columns[12].name, "imu.orientation_covariance[0]");
  EXPECT_EQ(table.columns[20].name, "imu.orientation_covariance[8]");
  EXPECT_EQ(table.columns[21].name, "imu.angular_velocity.x");
  EXPECT_EQ(table.columns[61].name, "VNYMR");
  EXPECT_EQ(table.record_time_ns.front(), 1678937272738054300LL);  // 1678937272.7380543
  EXPECT_NEAR(NanosToSeconds(table.record_time_ns.back() - table.record_time_ns.front()), 174.55,
              0.005);
  EXPECT_EQ(ColumnNamed(table, "header.seq").numbers[0], 2739.0);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.secs").numbers[0], 1678937272.0);
  EXPECT_EQ(ColumnNamed(table, "header.stamp.nsecs").numbers[0], 727392196.0);
  EXPECT_EQ(ColumnNamed(table, "header.frame_id").texts[0], "imu1_frame");
  // The quirk: the inner stamps' nsecs hold seconds. Raw values only; the assembler interprets.
  EXPECT_EQ(ColumnNamed(table, "imu.header.stamp.nsecs").numbers[0], 1678937272.0);
  EXPECT_EQ(ColumnNamed(table, "mag_field.header.stamp.nsecs").numbers[0], 1678937272.0);
  for (const char* name :
       {"imu.orientation_covariance[0]", "imu.angular_velocity_covariance[4]",
        "imu.linear_acceleration_covariance[8]", "mag_field.magnetic_field_covariance[3]"}) {
    EXPECT_EQ(ColumnNamed(table, name).numbers[0], 0.0) << name;  // "(0.0, 0.0, ...)" in the file
  }
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "imu.orientation.x").numbers[0], 0.345820511707522);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "imu.angular_velocity.z").numbers[0], -1e-05);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "imu.linear_acceleration.z").numbers[0], -9.751);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "mag_field.magnetic_field.z").numbers[0], 0.5023);
  const Column& vnymr = ColumnNamed(table, "VNYMR");
  EXPECT_EQ(vnymr.texts[0], std::string(kFirstCirclesSentence) + "\r\n");
  // Every raw sentence of the file is a valid $VNYMR with a checksum.
  std::size_t valid = 0;
  for (const std::string& s : vnymr.texts) {
    const VnymrResult r = ParseVnymr(s);
    valid += r.ok() && r.has_checksum;
  }
  EXPECT_EQ(valid, 6982u);
}

TEST(CsvRealData, AmpomahCirclesImuSameWithOneOrTwoThreads) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  CsvReadOptions one;
  one.threads = 1;
  CsvReadOptions two;
  two.threads = 2;
  const MessageTable a = ReadCsvFile(path, one).tables.at(0);
  const MessageTable b = ReadCsvFile(path, two).tables.at(0);  // 4.2 MB: split in two halves
  EXPECT_EQ(a.record_time_ns, b.record_time_ns);
  ASSERT_EQ(a.columns.size(), b.columns.size());
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    EXPECT_EQ(a.columns[c].name, b.columns[c].name);
    EXPECT_EQ(a.columns[c].texts, b.columns[c].texts) << a.columns[c].name;
    ASSERT_EQ(a.columns[c].numbers.size(), b.columns[c].numbers.size());
    for (std::size_t i = 0; i < a.columns[c].numbers.size(); ++i) {
      ASSERT_EQ(a.columns[c].numbers[i], b.columns[c].numbers[i]) << a.columns[c].name << i;
    }
  }
}

TEST(CsvRealData, AmpomahCirclesGnss) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const LogContents contents = ReadCsvFile(path);
  EXPECT_EQ(contents.format, "bagpy-csv");
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 175u);
  EXPECT_EQ(contents.skipped.Total(), 0u);
  const char* names[] = {"Header.seq",
                         "Header.stamp.secs",
                         "Header.stamp.nsecs",
                         "Header.frame_id",
                         "Latitude",
                         "Longitude",
                         "Altitude",
                         "HDOP",
                         "UTM_easting",
                         "UTM_northing",
                         "UTC",
                         "Zone",
                         "Letter",
                         "Message"};
  ASSERT_EQ(table.columns.size(), 14u);
  for (std::size_t i = 0; i < 14; ++i) EXPECT_EQ(table.columns[i].name, names[i]);
  EXPECT_EQ(table.record_time_ns.front(), 1678937273082033900LL);  // 1678937273.0820339
  EXPECT_EQ(table.record_time_ns.back(), 1678937447081568000LL);   // 1678937447.081568
  EXPECT_EQ(ColumnNamed(table, "Header.seq").numbers[0], 887.0);
  EXPECT_EQ(ColumnNamed(table, "Header.stamp.secs").numbers[0], 12473.0);  // seconds since midnight
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "Latitude").numbers[0], 42.336946);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "Longitude").numbers[0], -71.089605);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "HDOP").numbers[0], 1.1799999475479126);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "UTC").numbers[0], 1678850873.0);  // a day off
  EXPECT_EQ(ColumnNamed(table, "Zone").numbers[0], 19.0);
  EXPECT_EQ(ColumnNamed(table, "Letter").texts[0], "T");
  const std::string first_gga =
      "$GPGGA,032753.00,4220.21676,N,07105.37628,W,2,12,1.18,13.9,M,-33.2,M,,0000*59\r\n";
  EXPECT_EQ(ColumnNamed(table, "Message").texts[0], first_gga);
  std::size_t valid = 0;
  for (const std::string& s : ColumnNamed(table, "Message").texts) valid += ParseGga(s).ok();
  EXPECT_EQ(valid, 175u);
}

TEST(CsvRealData, AmpomahDrivingGnss) {
  NAV_REQUIRE_SHARED(path, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  const LogContents contents = ReadCsvFile(path);
  const MessageTable& table = contents.tables[0];
  ASSERT_EQ(table.size(), 868u);
  EXPECT_EQ(contents.skipped.Total(), 0u);
  EXPECT_EQ(table.record_time_ns.front(), 1678937495081291200LL);  // 1678937495.0812912
  EXPECT_EQ(table.record_time_ns.back(), 1678938362079347100LL);   // 1678938362.0793471
  EXPECT_EQ(ColumnNamed(table, "Header.stamp.secs").numbers[0], 12695.0);
  EXPECT_DOUBLE_EQ(ColumnNamed(table, "Latitude").numbers[0], 42.336987);
  EXPECT_EQ(ColumnNamed(table, "Message").texts[0],
            "$GPGGA,033135.00,4220.21922,N,07105.37225,W,2,12,1.20,14.2,M,-33.2,M,,0000*5E\r\n");
}

}  // namespace
}  // namespace nav
