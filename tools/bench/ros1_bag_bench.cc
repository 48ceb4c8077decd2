// ROS1 bag reading speed and memory (docs/benchmarks-history.md, "ROS1 bag reading").
//
// Each benchmark first writes itself a 1-hour recording like the lab's: /imu
// lab4_driver/Vectornav at 40 Hz (every field filled, a ~130-character $VNYMR bytes-repr string)
// and /gps lab4_driver/gps_msg at 1 Hz, as a ROS1 bag with the given chunk compression, in a
// temporary file. It then measures ReadRos1Bag on the memory-mapped file, bag -> tables:
//   bytes_per_second  file bytes read per second (target >= 150 MB/s uncompressed)
//   decoded_MB        the decoded values: 8 bytes per number and record time, the text bytes
//   peak_rss_MB       peak resident memory of a fresh process that maps and reads the bag once
//                     (the mapped file counts), and peak_rss_over_decoded (target < 3)
// The bag is written and the memory measured in child processes so neither inflates the other.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "nav/core/units.h"
#include "nav/io/file_bytes.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros1/ros1_bag_writer.h"

namespace nav {
namespace {

constexpr TimeNs kStartNs = 1679683297273661600;
constexpr double kDurationS = 3600.0;
constexpr double kImuRateHz = 40.0;

// Column lookup by name, cached (a table's columns are found by a linear search).
class ColumnCache {
 public:
  explicit ColumnCache(MessageTable& table) : table_(table) {}
  Column& Get(const std::string& name, Column::Kind kind) {
    auto it = index_.find(name);
    if (it == index_.end()) {
      table_.GetOrAdd(name, kind);
      it = index_.emplace(name, table_.columns.size() - 1).first;
    }
    return table_.columns[it->second];
  }

 private:
  MessageTable& table_;
  std::unordered_map<std::string, std::size_t> index_;
};

void Set(ColumnCache& table, const std::string& name, std::size_t row, double value) {
  table.Get(name, Column::Kind::kNumber).numbers[row] = value;
}

void SetText(ColumnCache& table, const std::string& name, std::size_t row, std::string value) {
  table.Get(name, Column::Kind::kText).texts[row] = std::move(value);
}

void AddHeader(ColumnCache& table, const std::string& prefix, std::size_t row, TimeNs stamp,
               const char* frame) {
  Set(table, prefix + ".seq", row, static_cast<double>(row));
  Set(table, prefix + ".stamp.secs", row, static_cast<double>(stamp / kNanosPerSecond));
  Set(table, prefix + ".stamp.nsecs", row, static_cast<double>(stamp % kNanosPerSecond));
  SetText(table, prefix + ".frame_id", row, frame);
}

// A car circling at 0.2 rad/s with noise: VN-100 body frame values, magnetometer in gauss.
MessageTable ImuTable(std::mt19937& random) {
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t rows = static_cast<std::size_t>(kDurationS * kImuRateHz);
  MessageTable table;
  table.topic = "/imu";
  table.message_type = "lab4_driver/Vectornav";
  table.record_time_ns.resize(rows);  // columns are created with `rows` values
  ColumnCache columns(table);
  for (std::size_t row = 0; row < rows; ++row) {
    const double t = static_cast<double>(row) / kImuRateHz;
    const TimeNs stamp = kStartNs + static_cast<TimeNs>(row) * 25'000'000;
    table.record_time_ns[row] = stamp + 7'000'000 + static_cast<TimeNs>((row % 4) * 6'000'000);
    const double heading_rad = std::fmod(0.2 * t, 2 * kPi);
    const double yaw_deg = heading_rad * kRadToDeg - 180.0;
    const double gyro_z = -0.2 + 0.002 * noise(random);
    const double accel[3] = {0.3 + 0.05 * noise(random), 1.1 + 0.05 * noise(random),
                             -9.772 + 0.05 * noise(random)};
    const double mag[3] = {0.25 * std::cos(heading_rad) + 0.2, -0.25 * std::sin(heading_rad),
                           0.5133 + 0.001 * noise(random)};
    AddHeader(columns, "header", row, stamp, "imu1_frame");
    AddHeader(columns, "imu.header", row, stamp, "imu1_frame");
    Set(columns, "imu.orientation.x", row, 0.01 * noise(random));
    Set(columns, "imu.orientation.y", row, 0.01 * noise(random));
    Set(columns, "imu.orientation.z", row, std::sin(heading_rad / 2));
    Set(columns, "imu.orientation.w", row, std::cos(heading_rad / 2));
    Set(columns, "imu.angular_velocity.x", row, 0.002 * noise(random));
    Set(columns, "imu.angular_velocity.y", row, 0.002 * noise(random));
    Set(columns, "imu.angular_velocity.z", row, gyro_z);
    Set(columns, "imu.linear_acceleration.x", row, accel[0]);
    Set(columns, "imu.linear_acceleration.y", row, accel[1]);
    Set(columns, "imu.linear_acceleration.z", row, accel[2]);
    AddHeader(columns, "mag_field.header", row, stamp, "imu1_frame");
    Set(columns, "mag_field.magnetic_field.x", row, mag[0]);
    Set(columns, "mag_field.magnetic_field.y", row, mag[1]);
    Set(columns, "mag_field.magnetic_field.z", row, mag[2]);
    for (int i = 0; i < 9; i += 4) {
      Set(columns, "imu.orientation_covariance[" + std::to_string(i) + "]", row, 1e-4);
      Set(columns, "imu.angular_velocity_covariance[" + std::to_string(i) + "]", row, 1e-6);
      Set(columns, "imu.linear_acceleration_covariance[" + std::to_string(i) + "]", row, 1e-3);
      Set(columns, "mag_field.magnetic_field_covariance[" + std::to_string(i) + "]", row, 1e-6);
    }
    char sentence[200];
    std::snprintf(sentence, sizeof(sentence),
                  "b'$VNYMR,%+08.3f,%+08.3f,%+08.3f,%+08.4f,%+08.4f,%+08.4f,%+07.3f,%+07.3f,"
                  "%+07.3f,%+010.6f,%+010.6f,%+010.6f*6B\\r\\n'",
                  yaw_deg, 6.595, 1.603, mag[0], mag[1], mag[2], accel[0], accel[1], accel[2],
                  0.000274, 0.000592, gyro_z);
    SetText(columns, "VNYMR", row, sentence);
  }
  return table;
}

MessageTable GpsTable(std::mt19937& random) {
  std::normal_distribution<double> noise(0.0, 1.0);
  const std::size_t rows = static_cast<std::size_t>(kDurationS);
  MessageTable table;
  table.topic = "/gps";
  table.message_type = "lab4_driver/gps_msg";
  table.record_time_ns.resize(rows);  // columns are created with `rows` values
  ColumnCache columns(table);
  for (std::size_t row = 0; row < rows; ++row) {
    const TimeNs stamp = kStartNs + static_cast<TimeNs>(row) * kNanosPerSecond;
    table.record_time_ns[row] = stamp + 39'000'000;
    const double angle = 0.2 * static_cast<double>(row);
    AddHeader(columns, "Header", row,
              67297 * kNanosPerSecond + static_cast<TimeNs>(row) * kNanosPerSecond, "GPS1_Frame");
    Set(columns, "Latitude", row, 42.337 + 1.5e-4 * std::sin(angle) + 1e-6 * noise(random));
    Set(columns, "Longitude", row, -71.0897 + 2e-4 * std::cos(angle) + 1e-6 * noise(random));
    Set(columns, "HDOP", row, 1.1);
    Set(columns, "Altitude", row, 12.0 + 0.5 * noise(random));
    Set(columns, "UTM_easting", row, 327850.0 + 16 * std::cos(angle));
    Set(columns, "UTM_northing", row, 4689330.0 + 16 * std::sin(angle));
    Set(columns, "UTC", row, 184137.0 + static_cast<double>(row));
    Set(columns, "Zone", row, 19);
    SetText(columns, "Letter", row, "T");
  }
  return table;
}

// Cuts the bag at its index position: a recording that was never closed (the reader scans).
bool RemoveIndex(const std::string& path) {
  const FileBytes file(path);
  const std::size_t at = file.bytes().substr(0, 4096).find("index_pos=");
  if (at == std::string_view::npos) return false;
  std::uint64_t index_pos = 0;
  std::memcpy(&index_pos, file.bytes().data() + at + 10, 8);
  std::filesystem::resize_file(path, index_pos);
  return true;
}

// Writes the benchmark's bag in a child process (so the parent's peak memory stays the reader's).
std::string WriteBag(Ros1Compression compression) {
  const char* names[] = {"none", "bz2", "lz4"};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("nav_ros1_bench_" + std::to_string(::getpid()) + "_" +
                             names[static_cast<int>(compression)] + ".bag"))
                               .string();
  const pid_t child = ::fork();
  if (child == 0) {
    std::mt19937 random(42);
    std::vector<MessageTable> tables;
    tables.push_back(ImuTable(random));
    tables.push_back(GpsTable(random));
    WriteRos1BagFile(path, tables, {compression, 768 * 1024});
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return "";
  return path;
}

double DecodedBytes(const LogContents& contents) {
  double bytes = 0;
  for (const MessageTable& table : contents.tables) {
    bytes += 8.0 * static_cast<double>(table.record_time_ns.size());
    for (const Column& column : table.columns) {
      bytes += 8.0 * static_cast<double>(column.numbers.size());
      for (const std::string& text : column.texts) bytes += static_cast<double>(text.size());
    }
  }
  return bytes;
}

// Reads the bag once in a fresh child: its peak RSS [MB] and the decoded size [MB].
bool MeasureMemory(const std::string& path, double* peak_rss_mb, double* decoded_mb) {
  int pipe_ends[2];
  if (::pipe(pipe_ends) != 0) return false;
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(pipe_ends[0]);
    double result[2] = {0, 0};
    {
      const FileBytes file(path);
      const LogContents contents = ReadRos1Bag(file.view());
      result[1] = DecodedBytes(contents) / 1e6;
      rusage usage{};
      ::getrusage(RUSAGE_SELF, &usage);
      result[0] = static_cast<double>(usage.ru_maxrss) / 1e3;  // ru_maxrss is in KiB
    }
    const bool ok = ::write(pipe_ends[1], result, sizeof(result)) == sizeof(result);
    ::_exit(ok ? 0 : 1);
  }
  ::close(pipe_ends[1]);
  double result[2] = {0, 0};
  const bool ok = ::read(pipe_ends[0], result, sizeof(result)) == sizeof(result);
  ::close(pipe_ends[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  *peak_rss_mb = result[0];
  *decoded_mb = result[1];
  return ok;
}

void BM_ReadRos1Bag(benchmark::State& state) {
  const auto compression = static_cast<Ros1Compression>(state.range(0));
  const bool with_index = state.range(1) != 0;
  const std::string path = WriteBag(compression);
  if (path.empty() || (!with_index && !RemoveIndex(path))) {
    state.SkipWithError("could not write the benchmark bag");
    return;
  }
  double peak_rss_mb = 0;
  double decoded_mb = 0;
  if (!MeasureMemory(path, &peak_rss_mb, &decoded_mb)) {
    state.SkipWithError("memory measurement failed");
    return;
  }
  const std::uint64_t file_bytes = std::filesystem::file_size(path);
  std::size_t messages = 0;
  for (auto _ : state) {
    const FileBytes file(path);
    const LogContents contents = ReadRos1Bag(file.view());
    messages = 0;
    for (const MessageTable& table : contents.tables) messages += table.size();
    benchmark::DoNotOptimize(messages);
  }
  std::filesystem::remove(path);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file_bytes));
  state.counters["file_MB"] = static_cast<double>(file_bytes) / 1e6;
  state.counters["messages"] = static_cast<double>(messages);
  state.counters["decoded_MB"] = decoded_mb;
  state.counters["peak_rss_MB"] = peak_rss_mb;
  state.counters["peak_rss_over_decoded"] = peak_rss_mb / decoded_mb;
  state.SetLabel(
      std::string(compression == Ros1Compression::kNone
                      ? "uncompressed"
                      : (compression == Ros1Compression::kLz4 ? "lz4 chunks" : "bz2 chunks")) +
      (with_index ? ", index" : ", no index (scan)"));
}

BENCHMARK(BM_ReadRos1Bag)
    ->ArgNames({"compression", "index"})
    ->Args({static_cast<int>(Ros1Compression::kNone), 1})
    ->Args({static_cast<int>(Ros1Compression::kNone), 0})
    ->Args({static_cast<int>(Ros1Compression::kLz4), 1})
    ->Args({static_cast<int>(Ros1Compression::kBz2), 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

}  // namespace
}  // namespace nav
