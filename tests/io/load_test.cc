// ReadLogs / LoadDrive: format sniffing, file-level errors, several files of one recording, and
// the real logs of ../shared asserting their MANIFEST.md numbers.
#include "nav/io/assembly/load.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/synthetic_drive.h"
#include "common/test_support.h"
#include "nav/core/units.h"
#include "nav/geo/geodesy.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/text/nmea.h"
#include "nav/sim/drive_files.h"

namespace nav {
namespace {

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string ErrorOf(const std::vector<std::string>& paths, const LoadOptions& options = {}) {
  try {
    LoadDrive(paths, options);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

void SetNumbers(MessageTable& table, const std::string& name, std::vector<double> values) {
  table.GetOrAdd(name, Column::Kind::kNumber).numbers = std::move(values);
}

double PathLengthM(const GpsSeries& gps) {
  double length = 0.0;
  for (std::size_t i = 1; i < gps.fixes.size(); ++i) {
    length += std::hypot(gps.fixes[i].utm_easting_m - gps.fixes[i - 1].utm_easting_m,
                         gps.fixes[i].utm_northing_m - gps.fixes[i - 1].utm_northing_m);
  }
  return length;
}

// Every double of the drive, compared as bits (NaN == NaN, -0 != 0).
bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

void ExpectSameDriveBits(const Drive& a, const Drive& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  ASSERT_EQ(a.gps.size(), b.gps.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    const ImuSample& x = a.imu.samples[i];
    const ImuSample& y = b.imu.samples[i];
    bool same = x.time_ns == y.time_ns && SameBits(x.onboard.yaw_enu_rad, y.onboard.yaw_enu_rad) &&
                SameBits(x.onboard.pitch_rad, y.onboard.pitch_rad) &&
                SameBits(x.onboard.roll_rad, y.onboard.roll_rad);
    for (int k = 0; k < 3; ++k) {
      same = same && SameBits(x.accel_mps2[k], y.accel_mps2[k]) &&
             SameBits(x.gyro_radps[k], y.gyro_radps[k]) && SameBits(x.mag_tesla[k], y.mag_tesla[k]);
    }
    differing += !same;
  }
  for (std::size_t i = 0; i < a.gps.size(); ++i) {
    const GpsFix& x = a.gps.fixes[i];
    const GpsFix& y = b.gps.fixes[i];
    differing += !(x.time_ns == y.time_ns && SameBits(x.latitude_deg, y.latitude_deg) &&
                   SameBits(x.longitude_deg, y.longitude_deg) &&
                   SameBits(x.utm_easting_m, y.utm_easting_m) &&
                   SameBits(x.utm_northing_m, y.utm_northing_m) && SameBits(x.hdop, y.hdop));
  }
  EXPECT_EQ(differing, 0u);
  EXPECT_EQ(a.imu.raw_sentences, b.imu.raw_sentences);
  EXPECT_EQ(a.gps.raw_sentences, b.gps.raw_sentences);
  EXPECT_EQ(a.metadata.skipped.counts(), b.metadata.skipped.counts());
  ASSERT_EQ(a.metadata.warnings.size(), b.metadata.warnings.size());
  for (std::size_t i = 0; i < a.metadata.warnings.size(); ++i) {
    EXPECT_EQ(a.metadata.warnings[i].message, b.metadata.warnings[i].message);
  }
}

// A drive of `minutes` written as a bagpy export shaped like the real ones: 62 IMU columns with
// quoted covariance tuples, bytes-repr sentences, CR/LF line ends. Returns the IMU and GPS paths.
std::vector<std::string> WriteRealShapedExport(double minutes, const std::string& directory,
                                               Drive* written) {
  testing::SyntheticOptions o;
  *written = testing::MakeSyntheticDrive(testing::CityDrive(minutes), o).drive;
  for (GpsFix& fix : written->gps.fixes) {  // the synthetic drive has UTM only
    const Eigen::Vector2d lat_lon = UtmToLatLon({fix.utm_easting_m, fix.utm_northing_m, 19, true});
    fix.latitude_deg = lat_lon.x();
    fix.longitude_deg = lat_lon.y();
    fix.hdop = 1.2;
  }
  sim::DriveFileOptions files;
  files.format = "csv";
  files.directory = directory;
  files.quirks = {"bytes-repr", "csv-crlf", "csv-covariance-tuples"};
  return sim::WriteDriveFiles(*written, files);
}

TEST(Load, RealShapedBagpyExportIsTheSameDriveOnOneAndTwoThreads) {
  // GIVEN a 12-minute drive written as a bagpy export shaped like the real ones: 62 IMU columns
  // with quoted covariance tuples, bytes-repr sentences, CR/LF line ends (over 2 MiB: split)
  Drive written;
  const std::string directory = testing::ScratchDir("RealShapedBagpyExport");
  const std::vector<std::string> paths = WriteRealShapedExport(12.0, directory, &written);
  ASSERT_EQ(paths.size(), 2u);
  ASSERT_GT(std::filesystem::file_size(paths[0]), 8u << 20);
  // WHEN it is loaded on one thread and on two
  const auto load = [&paths](int threads) {
    LoadOptions options;
    options.csv_threads = threads;
    return LoadDrive(paths, options);
  };
  const Drive a = load(1);
  const Drive b = load(2);
  // THEN every sample is read, and the two drives are the same to the bit
  EXPECT_EQ(a.imu.size(), written.imu.size());
  EXPECT_EQ(a.gps.size(), written.gps.size());
  EXPECT_EQ(a.metadata.skipped.Total(), 0u);
  EXPECT_TRUE(a.metadata.HasWarning("imu-sentence-bytes-repr"));
  EXPECT_EQ(a.imu.raw_sentences.size(), a.imu.size());
  ExpectSameDriveBits(a, b);
  if (!HasFailure()) std::filesystem::remove_all(directory);
}

TEST(Load, ColumnsReadForTheAssemblyGiveTheSameDriveAsEveryColumn) {
  // GIVEN a real-shaped bagpy export of 3 minutes
  Drive written;
  const std::string directory = testing::ScratchDir("ColumnsForAssembly");
  const std::vector<std::string> paths = WriteRealShapedExport(3.0, directory, &written);
  ASSERT_EQ(paths.size(), 2u);
  // WHEN it is read with every column and with the assembly's columns only
  const LoadOptions options;
  const LogContents every = ReadLogs(paths, options, ColumnsRead::kAll);
  const LogContents some = ReadLogs(paths, options, ColumnsRead::kForAssembly);
  // THEN the IMU table stores its aliased fields, stamps and sentences, and names the rest
  // (sequence numbers, frame ids, the 36 covariance elements) as unread: 62 columns either way
  ASSERT_EQ(every.tables.size(), 2u);
  ASSERT_EQ(some.tables.size(), 2u);
  const MessageTable& imu = some.tables[0];
  EXPECT_EQ(every.tables[0].columns.size(), 62u);
  EXPECT_EQ(imu.columns.size() + imu.unread_columns.size(), 62u);
  EXPECT_EQ(imu.columns.size(), 20u);  // 6 stamp fields, 13 of the IMU, VNYMR
  EXPECT_NE(imu.Find("imu.angular_velocity.z"), nullptr);
  EXPECT_NE(imu.Find("mag_field.header.stamp.nsecs"), nullptr);
  EXPECT_NE(imu.Find("VNYMR"), nullptr);
  EXPECT_EQ(imu.Find("header.seq"), nullptr);
  EXPECT_NE(std::find(imu.unread_columns.begin(), imu.unread_columns.end(),
                      "imu.linear_acceleration_covariance[8]"),
            imu.unread_columns.end());
  for (std::size_t t = 0; t < 2; ++t) {
    EXPECT_EQ(some.tables[t].size(), every.tables[t].size());
    EXPECT_EQ(some.tables[t].columns.size() + some.tables[t].unread_columns.size(),
              every.tables[t].columns.size());
  }
  // and the drives are the same to the bit, as is LoadDrive's
  ExpectSameDriveBits(AssembleDrive(every, options), AssembleDrive(some, options));
  ExpectSameDriveBits(AssembleDrive(every, options), LoadDrive(paths, options));
  if (!HasFailure()) std::filesystem::remove_all(directory);
}

TEST(Load, EmptyFileIsAClearError) {
  const std::string dir = testing::ScratchDir("Load.Empty");
  WriteFile(dir + "/empty.bag", "");
  const std::string message = ErrorOf({dir + "/empty.bag"});
  EXPECT_NE(message.find("empty.bag"), std::string::npos) << message;
  EXPECT_NE(message.find("empty file"), std::string::npos) << message;
  EXPECT_NE(message.find("expected a ROS1 bag"), std::string::npos) << message;
}

TEST(Load, UnknownFormatNamesTheFileOffsetAndWhatWasExpected) {
  const std::string dir = testing::ScratchDir("Load.Unknown");
  WriteFile(dir + "/image.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  const std::string message = ErrorOf({dir + "/image.png"});
  EXPECT_NE(message.find("image.png: at byte 0: unknown format"), std::string::npos) << message;
}

TEST(Load, MissingPathAndPlainDirectoryAreClearErrors) {
  const std::string dir = testing::ScratchDir("Load.Dirs");
  EXPECT_NE(ErrorOf({dir + "/nothing.bag"}).find("no such file"), std::string::npos);
  EXPECT_NE(ErrorOf({dir}).find("not a rosbag2 folder (no metadata.yaml and no .db3 / .mcap file)"),
            std::string::npos);
  EXPECT_NE(ErrorOf({}).find("no log given"), std::string::npos);
  EXPECT_NE(ErrorOf({dir}).find("it holds no such file"), std::string::npos) << ErrorOf({dir});
}

// A folder of logs (not a rosbag2 folder) names the log files below it, sorted.
TEST(Load, PlainDirectoryListsTheLogFilesBelowIt) {
  const std::string dir = testing::ScratchDir("Load.DirList");
  std::filesystem::create_directories(dir + "/LAB4/Data");
  WriteFile(dir + "/LAB4/Data/drive.BAG", "x");
  WriteFile(dir + "/LAB4/Data/donut.zip", "x");
  WriteFile(dir + "/LAB4/readme.md", "x");
  const std::string message = ErrorOf({dir});
  EXPECT_NE(message.find("pass its log files instead: LAB4/Data/donut.zip, LAB4/Data/drive.BAG"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("readme.md"), std::string::npos) << message;
}

// Writes a small NMEA text log: 40 Hz $VNYMR and 1 Hz $GPGGA with leading Unix timestamps.
std::string NmeaLog(int seconds) {
  std::string text;
  const double t0 = 1678937272.0;
  for (int i = 0; i < seconds * 40; ++i) {
    VnymrSentence s;
    s.yaw_deg = 10.0;
    s.pitch_deg = 1.0;
    s.roll_deg = 0.5;
    const double mag[3] = {0.25, 0.01, 0.5}, accel[3] = {0.1, 0.0, -9.8}, gyro[3] = {0, 0, 0.01};
    for (int k = 0; k < 3; ++k) {
      s.mag_gauss[k] = mag[k];
      s.accel_mps2[k] = accel[k];
      s.gyro_radps[k] = gyro[k];
    }
    char stamp[32];
    std::snprintf(stamp, sizeof(stamp), "%.3f ", t0 + i * 0.025);
    text += stamp + FormatVnymr(s) + "\r\n";
    if (i % 40 == 0) {
      GgaSentence g;
      g.utc_time_of_day_s = std::fmod(t0 + i * 0.025, 86400.0);
      g.latitude_deg = 42.336946 + 1e-5 * i;
      g.longitude_deg = -71.089605;
      g.fix_quality = 1;
      g.satellites = 9;
      g.hdop = 1.1;
      g.altitude_m = 14.0;
      std::snprintf(stamp, sizeof(stamp), "%.3f ", t0 + i * 0.025 + 0.08);
      text += stamp + FormatGpgga(g) + "\r\n";
    }
  }
  return text;
}

// A zip archive of stored (uncompressed) members: local headers, central directory, end record.
std::string StoredZip(const std::vector<std::pair<std::string, std::string>>& members) {
  const auto u16 = [](std::string& out, unsigned v) {
    out += static_cast<char>(v & 0xff);
    out += static_cast<char>((v >> 8) & 0xff);
  };
  const auto u32 = [&](std::string& out, std::uint32_t v) {
    u16(out, v & 0xffff);
    u16(out, v >> 16);
  };
  std::string zip, central;
  for (const auto& [name, data] : members) {
    const std::uint32_t offset = static_cast<std::uint32_t>(zip.size());
    const std::uint32_t crc = Crc32(data);
    const auto size = static_cast<std::uint32_t>(data.size());
    u32(zip, 0x04034b50);
    u16(zip, 20), u16(zip, 0), u16(zip, 0), u16(zip, 0),
        u16(zip, 0);  // version, flags, method, time, date
    u32(zip, crc), u32(zip, size), u32(zip, size);
    u16(zip, static_cast<unsigned>(name.size())), u16(zip, 0);
    zip += name + data;
    u32(central, 0x02014b50);
    u16(central, 20), u16(central, 20), u16(central, 0), u16(central, 0), u16(central, 0),
        u16(central, 0);
    u32(central, crc), u32(central, size), u32(central, size);
    u16(central, static_cast<unsigned>(name.size())), u16(central, 0), u16(central, 0),
        u16(central, 0), u16(central, 0);
    u32(central, 0), u32(central, offset);
    central += name;
  }
  const auto central_offset = static_cast<std::uint32_t>(zip.size());
  zip += central;
  u32(zip, 0x06054b50);
  u16(zip, 0), u16(zip, 0), u16(zip, static_cast<unsigned>(members.size())),
      u16(zip, static_cast<unsigned>(members.size()));
  u32(zip, static_cast<std::uint32_t>(central.size())), u32(zip, central_offset);
  u16(zip, 0);
  return zip;
}

// GIVEN a ROS1 bag whose only topic is of a type that holds no navigation data (a student's
// /chatter), THEN the error names the file, what was expected and what the bag holds; GIVEN the
// same bag with an /imu connection that never got a message beside a GPS topic, THEN the GPS
// loads and the empty topic is named.
TEST(Load, BagOfAnUnknownTypeOnlyOrWithAnEmptyTopicIsExplained) {
  const std::string dir = testing::ScratchDir("Load.UnknownType");
  MessageTable chatter;
  chatter.topic = "/chatter";
  chatter.message_type = "std_msgs/String";
  chatter.message_definition = "string data\n";
  chatter.GetOrAdd("data", Column::Kind::kText).texts = {"hello", "world"};
  chatter.record_time_ns = {1678937272 * kNanosPerSecond, 1678937273 * kNanosPerSecond};
  WriteRos1BagFile(dir + "/chatter.bag", {chatter});
  const std::string error = ErrorOf({dir + "/chatter.bag"});
  EXPECT_NE(error.find("chatter.bag: no IMU or GPS stream found (expected accelerometer/gyro "
                       "columns, $VNYMR sentences, latitude/longitude columns or GGA sentences); "
                       "it holds: /chatter (std_msgs/String)"),
            std::string::npos)
      << error;

  MessageTable imu;
  imu.topic = "/imu";
  imu.message_type = "sensor_msgs/Imu";
  imu.message_definition = Ros1KnownTypes().Ros1FullDefinition("sensor_msgs/Imu");
  MessageTable gps;
  gps.topic = "/fix";
  gps.message_type = "sensor_msgs/NavSatFix";
  gps.message_definition = Ros1KnownTypes().Ros1FullDefinition("sensor_msgs/NavSatFix");
  std::vector<double> secs, zeros, lat, lon, alt;
  for (int i = 0; i < 5; ++i) {
    gps.record_time_ns.push_back((1678937272 + i) * kNanosPerSecond);
    secs.push_back(1678937272 + i);
    zeros.push_back(0.0);
    lat.push_back(42.3369 + 1e-5 * i);
    lon.push_back(-71.0896);
    alt.push_back(14.0);
  }
  SetNumbers(gps, "header.stamp.secs", secs);
  SetNumbers(gps, "header.stamp.nsecs", zeros);
  SetNumbers(gps, "status.status", zeros);
  SetNumbers(gps, "latitude", lat);
  SetNumbers(gps, "longitude", lon);
  SetNumbers(gps, "altitude", alt);
  WriteRos1BagFile(dir + "/empty_imu.bag", {imu, gps});
  const Drive drive = LoadDrive({dir + "/empty_imu.bag"}, {});
  std::string report;
  for (const Warning& w : drive.metadata.warnings) report += w.code + ": " + w.message + "\n";
  EXPECT_EQ(drive.gps.size(), 5u) << report;
  EXPECT_TRUE(drive.imu.empty());
  EXPECT_TRUE(drive.metadata.HasWarning("imu-topic-empty"));
  EXPECT_TRUE(drive.metadata.HasWarning("no-imu"));
}

TEST(Load, ZipMembersAreSniffedAndUnknownOnesSkippedWithAWarning) {
  const std::string dir = testing::ScratchDir("Load.Zip");
  WriteFile(dir + "/log.zip", StoredZip({{"README.txt", "notes about the drive"},
                                         {"__MACOSX/._drive.log", "resource fork"},
                                         {"drive.log", NmeaLog(5)}}));
  const Drive drive = LoadDrive({dir + "/log.zip"}, {});
  EXPECT_EQ(drive.metadata.format, "zip(nmea-text)");
  EXPECT_EQ(drive.imu.size(), 200u);
  EXPECT_EQ(drive.gps.size(), 5u);
  std::size_t skipped_members = 0;
  for (const Warning& w : drive.metadata.warnings)
    skipped_members += w.code == "zip-member-skipped";
  EXPECT_EQ(skipped_members, 2u);
  WriteFile(dir + "/empty.zip", StoredZip({{"README.txt", "no logs here"}}));
  EXPECT_NE(ErrorOf({dir + "/empty.zip"}).find("zip archive holds no readable log"),
            std::string::npos);
}

// A zip cut off inside its member (patel-avish's donut.zip shape; a truncated download): the
// member's prefix is read as a log cut off there, loudly; it used to be an error ("no zip
// end-of-central-directory record") that lost every sample.
TEST(Load, CutOffZipKeepsTheSamplesBeforeTheCut) {
  const std::string dir = testing::ScratchDir("Load.CutZip");
  const std::string log = NmeaLog(20);
  std::string zip = StoredZip({{"drive.log", log}});
  const std::size_t data_at = 30 + std::string("drive.log").size();
  WriteFile(dir + "/cut.zip", zip.substr(0, data_at + log.size() / 2));
  const Drive drive = LoadDrive({dir + "/cut.zip"}, {});
  EXPECT_TRUE(drive.metadata.HasWarning("zip-damaged"));
  EXPECT_GT(drive.imu.size(), 300u);
  EXPECT_LT(drive.imu.size(), 800u);
  EXPECT_GE(drive.gps.size(), 8u);
  // Cut inside the local header: still the archive's error.
  WriteFile(dir + "/header.zip", zip.substr(0, 25));
  EXPECT_NE(ErrorOf({dir + "/header.zip"}).find("no zip end-of-central-directory record"),
            std::string::npos);
}

TEST(Load, NmeaTextLogIsSniffedAndAssembled) {
  const std::string dir = testing::ScratchDir("Load.Nmea");
  WriteFile(dir + "/drive.log", NmeaLog(10));
  const Drive drive = LoadDrive({dir + "/drive.log"}, {});
  EXPECT_EQ(drive.metadata.format, "nmea-text");
  EXPECT_EQ(drive.imu.size(), 400u);
  EXPECT_EQ(drive.gps.size(), 10u);
  EXPECT_NEAR(drive.metadata.imu.rate_hz, 40.0, 0.01);
  EXPECT_EQ(drive.metadata.mag_unit_detected, "gauss");
  EXPECT_EQ(drive.imu.raw_sentences.size(), 400u);
  EXPECT_NEAR(drive.imu.samples[0].accel_mps2.z(), 9.8, 1e-9);
}

TEST(Load, SeparateImuAndGpsCsvFilesMergeIntoOneDrive) {
  const std::string dir = testing::ScratchDir("Load.SeparateCsv");
  std::string imu = "t,ax,ay,az,gx,gy,gz,mx,my,mz\n";
  for (int i = 0; i < 200; ++i) {
    char line[200];
    std::snprintf(line, sizeof(line), "%.3f,0.1,0.0,-9.8,0.0,0.0,0.02,2.5e-5,1e-6,5e-5\n",
                  1678937272.0 + i * 0.025);
    imu += line;
  }
  std::string gps = "t,lat,lon,alt\n";
  for (int i = 0; i < 5; ++i) {
    char line[200];
    std::snprintf(line, sizeof(line), "%.3f,%.7f,-71.089605,14.0\n", 1678937272.5 + i,
                  42.336946 + 1e-5 * i);
    gps += line;
  }
  WriteFile(dir + "/imu.csv", imu);
  WriteFile(dir + "/gps.csv", gps);
  const Drive drive = LoadDrive({dir + "/imu.csv", dir + "/gps.csv"}, {});
  EXPECT_EQ(drive.metadata.source_files.size(), 2u);
  EXPECT_EQ(drive.imu.size(), 200u);
  EXPECT_EQ(drive.gps.size(), 5u);
  EXPECT_EQ(drive.metadata.mag_unit_detected, "tesla");
  EXPECT_EQ(drive.metadata.imu.clock, "t");
  EXPECT_EQ(drive.metadata.segments.size(), 1u);
}

TEST(Load, HeaderlessCsvWithSpilledSentencesFindsItsStampByContent) {
  // GIVEN a headerless export: seq, secs, nsecs, frame, then an unquoted $VNYMR over many fields.
  const std::string dir = testing::ScratchDir("Load.Headerless");
  std::string text;
  for (int i = 0; i < 40; ++i) {
    VnymrSentence s;
    s.yaw_deg = 16.5;
    s.pitch_deg = 2.9;
    s.roll_deg = 1.5;
    const double mag[3] = {0.2457, 0.0148, 0.5023}, accel[3] = {0.471, -0.248, -9.751};
    for (int k = 0; k < 3; ++k) {
      s.mag_gauss[k] = mag[k];
      s.accel_mps2[k] = accel[k];
      s.gyro_radps[k] = 0.001 * k;
    }
    text += std::to_string(i) + ",1678937272," + std::to_string(TimeNs{i} * 25000000) +
            ",imu1_frame," + FormatVnymr(s) + "\n";
  }
  WriteFile(dir + "/imu_noheader.csv", text);
  const Drive drive = LoadDrive({dir + "/imu_noheader.csv"}, {});
  EXPECT_EQ(drive.imu.size(), 40u);
  EXPECT_EQ(drive.metadata.imu.clock, "col1+col2 (secs, nsecs by content)");
  EXPECT_NEAR(drive.metadata.imu.rate_hz, 40.0, 1e-6);
  EXPECT_TRUE(drive.metadata.HasWarning("csv-headerless"));
  EXPECT_NEAR(drive.imu.samples[0].accel_mps2.z(), 9.751, 1e-9);
}

TEST(Load, ColumnMapFileNamesUnrecognisedCsvColumns) {
  const std::string dir = testing::ScratchDir("Load.ColumnMap");
  std::string csv = "when,f1,f2,f3,w1,w2,w3\n";
  for (int i = 0; i < 100; ++i) {
    csv += std::to_string(1678937272.0 + i * 0.025) + ",0.1,0.0,-9.8,0.0,0.0,0.01\n";
  }
  WriteFile(dir + "/imu.csv", csv);
  WriteFile(dir + "/map.txt",
            "time = when\naccel.x = f1\naccel.y = f2\naccel.z = f3\ngyro.x = w1\n"
            "gyro.y = w2\ngyro.z = w3\n");
  EXPECT_NE(ErrorOf({dir + "/imu.csv"}).find("no IMU or GPS stream"), std::string::npos);
  LoadOptions options;
  options.column_map_file = dir + "/map.txt";
  const Drive drive = LoadDrive({dir + "/imu.csv"}, options);
  EXPECT_EQ(drive.imu.size(), 100u);
  EXPECT_NEAR(drive.metadata.imu.rate_hz, 40.0, 0.01);
  EXPECT_TRUE(drive.metadata.HasWarning("csv-column-map"));
}

TEST(LoadRealData, AmpomahCirclesImuAndGnss) {
  NAV_REQUIRE_SHARED(imu, "ampomah-i/LAB4/Analysis/data_going_in_circles/imu.csv");
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_going_in_circles/gnss.csv");
  const Drive drive = LoadDrive({imu, gnss}, {});
  const DriveMetadata& m = drive.metadata;
  // MANIFEST: IMU 6982 rows, 174.5 s, 40.0 Hz on header stamps.
  EXPECT_EQ(drive.imu.size(), 6982u);
  EXPECT_NEAR(m.imu.duration_s, 174.52, 0.01);
  EXPECT_NEAR(m.imu.rate_hz, 40.0, 0.05);
  EXPECT_EQ(m.imu.clock, "header.stamp");
  EXPECT_NE(m.imu.clock_reason.find("imu.header.stamp: its nsecs field holds"), std::string::npos)
      << m.imu.clock_reason;
  EXPECT_NE(m.imu.clock_reason.find("not record time: irregular"), std::string::npos)
      << m.imu.clock_reason;
  // GPS 175 @ 1 Hz on record time (header = seconds since midnight, UTC a day off).
  EXPECT_EQ(drive.gps.size(), 175u);
  EXPECT_NEAR(m.gps.rate_hz, 1.0, 0.01);
  EXPECT_EQ(m.gps.clock, "record time");
  EXPECT_NE(m.gps.clock_reason.find("seconds since UTC midnight"), std::string::npos);
  EXPECT_NE(m.gps.clock_reason.find("1.00 days"), std::string::npos) << m.gps.clock_reason;
  EXPECT_EQ(m.mag_unit_detected, "gauss");
  EXPECT_TRUE(m.HasWarning("mag-unit-gauss"));
  EXPECT_TRUE(m.HasWarning("onboard-quaternion-degrees"));
  EXPECT_FALSE(m.HasWarning("gps-utm-mismatch"));
  EXPECT_EQ(m.segments.size(), 1u);
  EXPECT_EQ(drive.imu.raw_sentences.size(), 6982u);
  // Median |B| 0.575 G = 57.5 uT.
  std::vector<double> norms;
  for (const ImuSample& s : drive.imu.samples) norms.push_back(s.mag_tesla.norm());
  std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
  EXPECT_NEAR(norms[norms.size() / 2], 57.5e-6, 0.2e-6);
}

TEST(LoadRealData, AmpomahDrivingGnss) {
  NAV_REQUIRE_SHARED(gnss, "ampomah-i/LAB4/Analysis/data_driving/gnss.csv");
  const Drive drive = LoadDrive({gnss}, {});
  EXPECT_EQ(drive.gps.size(), 868u);
  EXPECT_NEAR(drive.metadata.gps.duration_s, 867.0, 0.05);
  EXPECT_NEAR(PathLengthM(drive.gps), 4312.9, 1.0);
  EXPECT_EQ(drive.metadata.gps.clock, "record time");
  EXPECT_TRUE(drive.metadata.HasWarning("no-imu"));
  EXPECT_EQ(drive.gps.fixes.front().fix_quality, 2);
}

TEST(LoadRealData, PatelDonutZip) {
  NAV_REQUIRE_SHARED(zip, "patel-avish/LAB4/Data/donut.zip");
  const Drive drive = LoadDrive({zip}, {});
  const DriveMetadata& m = drive.metadata;
  // MANIFEST: IMU 6206 msgs at 40.0 Hz over 155.14 s on header stamps; GPS 156 fixes at 1 Hz on
  // record time (GPS Header.stamp = seconds since UTC midnight); magnetometer in gauss.
  EXPECT_EQ(m.format, "zip(ros1-bag)");
  EXPECT_EQ(drive.imu.size(), 6206u);
  EXPECT_NEAR(m.imu.rate_hz, 40.0, 0.05);
  EXPECT_NEAR(m.imu.duration_s, 155.14, 0.01);
  EXPECT_EQ(m.imu.clock, "header.stamp");
  EXPECT_TRUE(m.HasWarning("clock-record-bunched"));
  EXPECT_EQ(drive.gps.size(), 156u);
  EXPECT_NEAR(m.gps.rate_hz, 1.0, 0.01);
  EXPECT_NEAR(m.gps.duration_s, 155.01, 0.01);
  EXPECT_EQ(m.gps.clock, "record time");
  EXPECT_TRUE(m.HasWarning("clock-seconds-since-midnight"));
  EXPECT_EQ(m.mag_unit_detected, "gauss");
  EXPECT_FALSE(m.HasWarning("gps-utm-mismatch"));
  EXPECT_EQ(m.segments.size(), 1u);
  // Raw sentences are kept as the bag stored them (Python bytes reprs) and parsed.
  ASSERT_EQ(drive.imu.raw_sentences.size(), 6206u);
  EXPECT_EQ(drive.imu.raw_sentences[0].rfind("b'$VNYMR,", 0), 0u);
  EXPECT_FALSE(m.HasWarning("imu-sentence-unparsed"));
  EXPECT_NEAR(PathLengthM(drive.gps), 515.2, 1.0);
}

TEST(LoadRealData, RamirezDrivingDb3OneHertzImu) {
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  LoadOptions options;
  options.msg_paths = {msg};
  const Drive drive = LoadDrive({folder}, options);
  const DriveMetadata& m = drive.metadata;
  // MANIFEST: 1258 IMU msgs (1.0 Hz), 1255 GPS fixes (1.0 Hz), 1257 s, GPS path 3.79 km, tesla.
  EXPECT_EQ(m.format, "rosbag2-sqlite3");
  EXPECT_EQ(drive.imu.size(), 1258u);
  EXPECT_NEAR(m.imu.rate_hz, 1.0, 0.01);
  EXPECT_NEAR(m.imu.duration_s, 1257.03, 0.01);
  EXPECT_TRUE(m.HasWarning("imu-low-rate"));
  EXPECT_EQ(drive.gps.size(), 1255u);
  EXPECT_NEAR(m.gps.rate_hz, 1.0, 0.01);
  EXPECT_NEAR(m.gps.duration_s, 1254.05, 0.01);
  EXPECT_NEAR(PathLengthM(drive.gps), 3788.1, 2.0);
  EXPECT_EQ(m.mag_unit_detected, "tesla");
  EXPECT_EQ(m.segments.size(), 1u);
  EXPECT_EQ(drive.imu.raw_sentences.size(), 1258u);
  EXPECT_FALSE(m.HasWarning("imu-sentence-mismatch"));
}

TEST(LoadRealData, RamirezCirclesDb3TwoRecordings) {
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_going_in_circles");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  LoadOptions options;
  options.msg_paths = {msg};
  const Drive drive = LoadDrive({folder}, options);
  const DriveMetadata& m = drive.metadata;
  // MANIFEST: 222 IMU + 221 GPS; 5017 s span with a 4797 s gap (two recording runs); tesla; 1 Hz.
  EXPECT_EQ(drive.imu.size(), 222u);
  EXPECT_EQ(drive.gps.size(), 221u);
  EXPECT_NEAR(m.imu.duration_s, 5017.21, 0.01);
  ASSERT_EQ(m.imu.gaps.size(), 1u);
  EXPECT_NEAR(m.imu.gaps[0].duration_s(), 4797.19, 0.01);
  ASSERT_EQ(m.segments.size(), 2u);
  EXPECT_TRUE(m.HasWarning("recording-segments"));
  EXPECT_TRUE(m.HasWarning("imu-low-rate"));
  EXPECT_EQ(m.mag_unit_detected, "tesla");
}

TEST(LoadRealData, RamirezWithoutMsgPathNamesTheTypeAndTheOption) {
  NAV_REQUIRE_SHARED(folder, "ramirez-adr/LAB4/src/data/data_driving");
  try {
    LoadDrive({folder}, {});
    FAIL() << "expected an error";
  } catch (const Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("imu_msg"), std::string::npos) << message;
    EXPECT_NE(message.find("--msg-path"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace nav
