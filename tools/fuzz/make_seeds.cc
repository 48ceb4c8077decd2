// nav_fuzz_seeds OUT_DIR: writes the seed corpus of every fuzz target (OUT_DIR/<target>/...) with
// the project's own writers from a 2-second synthetic drive (10 Hz IMU, 1 Hz GPS), so the seeds
// are small valid files of each format. tools/fuzz/seeds/ holds hand-written text seeds.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "common/synthetic_drive.h"
#include "nav/core/error.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/checksums.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv_writer.h"

namespace fs = std::filesystem;

namespace {

void WriteSeed(const fs::path& dir, const std::string& target, const std::string& name,
               const std::string& bytes) {
  fs::create_directories(dir / target);
  std::ofstream out(dir / target / name, std::ios::binary);
  out << bytes;
  if (!out) throw nav::Error("cannot write seed " + (dir / target / name).string());
}

void PutLe(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}

// A zip archive of stored members (local headers, central directory, end record).
std::string StoredZip(const std::vector<std::pair<std::string, std::string>>& members) {
  std::string zip, central;
  for (const auto& [name, data] : members) {
    const std::uint32_t crc = nav::Crc32(data);
    const std::size_t offset = zip.size();
    for (std::string* header : {&zip, &central}) {
      const bool is_central = header == &central;
      PutLe(*header, is_central ? 0x02014b50 : 0x04034b50, 4);
      if (is_central) PutLe(*header, 20, 2);  // made by
      PutLe(*header, 20, 2);                  // version needed
      PutLe(*header, 0, 2);                   // flags
      PutLe(*header, 0, 2);                   // method: stored
      PutLe(*header, 0, 4);                   // time, date
      PutLe(*header, crc, 4);
      PutLe(*header, data.size(), 4);
      PutLe(*header, data.size(), 4);
      PutLe(*header, name.size(), 2);
      PutLe(*header, 0, 2);  // extra
      if (is_central) {
        PutLe(*header, 0, 2);  // comment
        PutLe(*header, 0, 2);  // disk
        PutLe(*header, 0, 2);  // internal attributes
        PutLe(*header, 0, 4);  // external attributes
        PutLe(*header, offset, 4);
      }
      *header += name;
    }
    zip += data;
  }
  const std::size_t central_offset = zip.size();
  zip += central;
  PutLe(zip, 0x06054b50, 4);
  PutLe(zip, 0, 4);  // disks
  PutLe(zip, members.size(), 2);
  PutLe(zip, members.size(), 2);
  PutLe(zip, central.size(), 4);
  PutLe(zip, central_offset, 4);
  PutLe(zip, 0, 2);
  return zip;
}

std::string ReadAll(const fs::path& path) {
  const nav::FileBytes file(path.string());
  return std::string(file.bytes());
}

// The first row of `table` serialised as ROS1, prefixed by the fuzz entry's type index.
std::string Ros1Message(char type_index, const nav::MessageTable& table) {
  const nav::MessageRegistry registry = nav::Ros1KnownTypes();
  const nav::Ros1Encoder encoder(registry, table.message_type, table);
  std::string out(1, type_index);
  encoder.Encode(table, 0, &out);
  return out;
}

std::string CdrMessage(char type_index, const nav::MessageTable& table) {
  nav::MessageRegistry registry(nav::RosDialect::kRos2);
  nav::AddRos2StandardTypes(registry);
  const nav::CdrCodec codec(registry, table.message_type);
  std::string out(1, type_index);
  codec.BindForEncoding(table).Encode(0, &out);
  return out;
}

std::vector<std::string> Sentences(const std::vector<nav::MessageTable>& tables) {
  std::vector<std::string> sentences;
  for (const nav::MessageTable& table : tables) {
    for (const nav::Column& column : table.columns) {
      if (column.kind != nav::Column::Kind::kText) continue;
      for (const std::string& text : column.texts) {
        if (!text.empty() && text.front() == '$') sentences.push_back(text);
      }
    }
  }
  return sentences;
}

const nav::MessageTable& TableOfType(const std::vector<nav::MessageTable>& tables,
                                     const std::string& type) {
  for (const nav::MessageTable& table : tables) {
    if (table.message_type == type) return table;
  }
  throw nav::Error("seed drive has no table of type " + type);
}

void WriteSeeds(const fs::path& dir) {
  nav::testing::SyntheticOptions options;
  options.imu_rate_hz = 10.0;
  const nav::Drive drive = nav::testing::MakeCircles(options, 2.0).drive;
  nav::DriveTablesOptions lab4_options;
  lab4_options.gps_sentence_column = true;  // a raw $GPGGA column, as ampomah-i's driver wrote
  const auto lab4 = nav::DriveToTables(drive, lab4_options);
  nav::DriveTablesOptions standard_options;
  standard_options.layout = nav::DriveTableLayout::kStandard;
  standard_options.mag_unit = "tesla";
  const auto standard = nav::DriveToTables(drive, standard_options);
  standard_options.ros2 = true;
  const auto standard2 = nav::DriveToTables(drive, standard_options);
  nav::DriveTablesOptions lab4_ros2_options;
  lab4_ros2_options.ros2 = true;
  const auto lab4_ros2 = nav::DriveToTables(drive, lab4_ros2_options);

  WriteSeed(dir, "ros1_bag", "lab4.bag", nav::WriteRos1Bag(lab4));
  WriteSeed(dir, "ros1_bag", "standard_lz4.bag",
            nav::WriteRos1Bag(standard, {nav::Ros1Compression::kLz4}));
  WriteSeed(dir, "ros1_bag", "lab4_bz2.bag", nav::WriteRos1Bag(lab4, {nav::Ros1Compression::kBz2}));

  WriteSeed(dir, "ros1_deserialize", "vectornav", Ros1Message(1, lab4.front()));
  WriteSeed(dir, "ros1_deserialize", "navsatfix",
            Ros1Message(2, TableOfType(standard, "sensor_msgs/NavSatFix")));

  const nav::MessageRegistry ros1 = nav::Ros1KnownTypes();
  WriteSeed(dir, "message_definition", "vectornav.msg",
            std::string(1, '\0') + ros1.Ros1FullDefinition("lab4_driver/Vectornav"));
  nav::MessageRegistry ros2(nav::RosDialect::kRos2);
  nav::AddRos2StandardTypes(ros2);
  WriteSeed(dir, "message_definition", "imu2.msg",
            std::string(1, '\1') + nav::Ros2FullDefinition(ros2, "sensor_msgs/msg/Imu"));

  const std::string imu_csv = nav::WriteCsv(lab4.front());
  const std::string gps_csv = nav::WriteCsv(lab4.back());
  for (const char* target : {"csv", "assemble_csv"}) {
    WriteSeed(dir, target, "imu.csv", imu_csv);
    WriteSeed(dir, target, "gps.csv", gps_csv);
  }

  const std::vector<std::string> sentences = Sentences(lab4);
  std::string log;
  for (const std::string& sentence : sentences) {
    WriteSeed(dir, "nmea", sentence.substr(1, 5), sentence);  // the last of each kind
    log += sentence + "\r\n";
  }
  WriteSeed(dir, "nmea_log", "log.txt", log);

  WriteSeed(dir, "zip", "bag_and_csv.zip",
            StoredZip({{"drive/imu.csv", imu_csv}, {"drive/log.txt", log}}));

  WriteSeed(dir, "mcap", "ros2_zstd.mcap", nav::EncodeMcap(standard2, {}));
  nav::McapWriteOptions mcap_ros1;
  mcap_ros1.compression = "lz4";
  mcap_ros1.message_encoding = "ros1";
  WriteSeed(dir, "mcap", "ros1_lz4.mcap", nav::EncodeMcap(lab4, mcap_ros1));

  WriteSeed(dir, "cdr", "imu", CdrMessage(1, TableOfType(standard2, "sensor_msgs/msg/Imu")));
  WriteSeed(dir, "cdr", "navsatfix",
            CdrMessage(2, TableOfType(standard2, "sensor_msgs/msg/NavSatFix")));

  const fs::path bag2 = dir / "rosbag2_scratch";
  fs::remove_all(bag2);
  nav::Rosbag2WriteOptions rosbag2_options;
  rosbag2_options.write_message_definitions = true;  // the lab4 ROS2 types are not built in
  nav::WriteRosbag2(bag2.string(), lab4_ros2, rosbag2_options);
  for (const auto& entry : fs::directory_iterator(bag2)) {
    if (entry.path().extension() == ".db3") {
      WriteSeed(dir, "rosbag2_db3", "lab4.db3", ReadAll(entry.path()));
    } else if (entry.path().filename() == "metadata.yaml") {
      WriteSeed(dir, "rosbag2_metadata", "metadata.yaml", ReadAll(entry.path()));
    }
  }
  fs::remove_all(bag2);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: nav_fuzz_seeds OUT_DIR\n";
    return 2;
  }
  try {
    WriteSeeds(argv[1]);
  } catch (const std::exception& error) {
    std::cerr << "nav_fuzz_seeds: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
