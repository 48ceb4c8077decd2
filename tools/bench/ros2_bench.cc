// ROS2 reading speed (docs/benchmarks-history.md, "ROS2 reading").
//
// A 1-hour recording of a VN-100 driver at 40 Hz (imu_msg/msg/IMUmsg as in the ramirez-adr bags:
// Header + sensor_msgs/Imu + sensor_msgs/MagneticField + the raw $VNYMR string, ~690 bytes of
// CDR) and a 1 Hz GPS (gps_driver_msgs/msg/GpsMsg) is generated once, written as an MCAP file
// (uncompressed, zstd, lz4) and as a rosbag2 SQLite3 folder in a temporary folder, then
// BM_ReadMcap / BM_ReadRosbag2 measure mmap + decoding into MessageTables (bytes/s = file bytes).
// Target: >= 150 MB/s for the uncompressed MCAP.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"

namespace nav {
namespace {

constexpr int kImuRateHz = 40;
constexpr int kDurationS = 3600;
constexpr TimeNs kStartNs = 1'774'632'156'300'155'189;

MessageRegistry BenchRegistry() {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  registry.AddDefinition("imu_msg/msg/IMUmsg",
                         "std_msgs/Header header\nsensor_msgs/Imu imu\n"
                         "sensor_msgs/MagneticField mag_field\nstring raw_imu_string\n",
                         "bench");
  registry.AddDefinition("gps_driver_msgs/msg/GpsMsg",
                         "std_msgs/Header header\nfloat64 latitude\nfloat64 longitude\n"
                         "float64 altitude\nfloat64 hdop\nfloat64 utm_easting\n"
                         "float64 utm_northing\nstring utc\nstring zone\nstring letter\n",
                         "bench");
  return registry;
}

// A table of `rows` messages of `type` every `period_ns`, values from a seeded generator.
MessageTable SyntheticTable(const MessageRegistry& registry, const std::string& topic,
                            const std::string& type, std::size_t rows, TimeNs period_ns) {
  const CdrCodec codec(registry, type);
  MessageTable table;
  table.topic = topic;
  table.message_type = type;
  table.message_definition = Ros2FullDefinition(registry, type);
  codec.PrepareTable(table);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  table.record_time_ns.reserve(rows);
  for (Column& column : table.columns) {
    column.numbers.reserve(column.kind == Column::Kind::kNumber ? rows : 0);
    column.texts.reserve(column.kind == Column::Kind::kText ? rows : 0);
  }
  for (std::size_t row = 0; row < rows; ++row) {
    const TimeNs t = kStartNs + static_cast<TimeNs>(row) * period_ns;
    table.record_time_ns.push_back(t + 1'100'000);
    for (Column& column : table.columns) {
      if (column.kind == Column::Kind::kText) {
        column.texts.push_back(column.name == "raw_imu_string"
                                   ? "$VNYMR,-168.021,+001.978,-001.345,-00.2535,+00.1247,+00.3931,"
                                     "+00.301,+00.256,-09.486,+00.000860,+00.000190,-00.000289*6C"
                                   : "IMU1_Frame");
      } else if (column.name.find("stamp.sec") != std::string::npos &&
                 column.name.find("nanosec") == std::string::npos) {
        column.numbers.push_back(static_cast<double>(t / kNanosPerSecond));
      } else if (column.name.find("stamp.nanosec") != std::string::npos) {
        column.numbers.push_back(static_cast<double>(t % kNanosPerSecond));
      } else {
        column.numbers.push_back(noise(rng));
      }
    }
  }
  return table;
}

// The recording's files, written once per process into a temporary folder (removed at exit).
class Recording {
 public:
  Recording() {
    folder_ =
        (std::filesystem::temp_directory_path() / ("nav_ros2_bench_" + std::to_string(::getpid())))
            .string();
    std::filesystem::create_directories(folder_);
    const MessageRegistry registry = BenchRegistry();
    const std::vector<MessageTable> tables = {
        SyntheticTable(registry, "/imu", "imu_msg/msg/IMUmsg",
                       static_cast<std::size_t>(kImuRateHz) * kDurationS,
                       kNanosPerSecond / kImuRateHz),
        SyntheticTable(registry, "/gps", "gps_driver_msgs/msg/GpsMsg",
                       static_cast<std::size_t>(kDurationS), kNanosPerSecond)};
    for (const char* compression : {"", "zstd", "lz4"}) {
      McapWriteOptions options;
      options.compression = compression;
      WriteMcap(McapPath(compression), tables, options);
    }
    Rosbag2WriteOptions bag_options;
    bag_options.write_message_definitions = true;  // the custom types travel with the bag
    WriteRosbag2(Rosbag2Path(), tables, bag_options);
  }
  ~Recording() {
    std::error_code error;
    std::filesystem::remove_all(folder_, error);
  }
  std::string McapPath(const std::string& compression) const {
    return folder_ + "/drive_" + (compression.empty() ? "none" : compression) + ".mcap";
  }
  std::string Rosbag2Path() const { return folder_ + "/drive_db3"; }

 private:
  std::string folder_;
};

const Recording& TheRecording() {
  static const Recording recording;
  return recording;
}

void ReadMcapFile(benchmark::State& state, const std::string& compression) {
  const std::string path = TheRecording().McapPath(compression);
  std::size_t bytes = 0;
  std::size_t rows = 0;
  for (auto _ : state) {
    const FileBytes file(path);
    bytes = file.bytes().size();
    const LogContents contents = ReadMcap(file.view(), {});
    rows = contents.tables.at(0).size() + contents.tables.at(1).size();
    benchmark::DoNotOptimize(contents.tables.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["messages"] = static_cast<double>(rows);
}

void BM_ReadMcapUncompressed(benchmark::State& state) { ReadMcapFile(state, ""); }
void BM_ReadMcapZstd(benchmark::State& state) { ReadMcapFile(state, "zstd"); }
void BM_ReadMcapLz4(benchmark::State& state) { ReadMcapFile(state, "lz4"); }

void BM_ReadRosbag2Sqlite(benchmark::State& state) {
  const std::string folder = TheRecording().Rosbag2Path();
  std::size_t bytes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() == ".db3") bytes += entry.file_size();
  }
  for (auto _ : state) {
    const LogContents contents = ReadRosbag2(folder, {});
    benchmark::DoNotOptimize(contents.tables.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
}

BENCHMARK(BM_ReadMcapUncompressed)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadMcapZstd)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadMcapLz4)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_ReadRosbag2Sqlite)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace nav
