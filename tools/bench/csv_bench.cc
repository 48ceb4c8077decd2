// CSV and NMEA reading speed (docs/benchmarks-history.md, "CSV and NMEA reading").
//
// BM_ReadBagpyImuCsv writes a 1-hour, 40 Hz bagpy-style IMU export with the columns of the
// ampomah-i imu.csv (covariance tuples, the quoted $VNYMR with CR/LF: ~600 bytes a row, ~86 MB)
// to a temporary file once, then measures mmap + ReadCsv of it (target: < 0.3 s). The argument
// is the number of threads. BM_ReadLogsBagpyImuCsv reads the same file as LoadDrive does: ReadLogs
// storing only the columns the assembly reads (ColumnsRead::kForAssembly). BM_ParseVnymr /
// BM_ParseGga measure sentence parsing.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "nav/core/units.h"
#include "nav/io/assembly/load.h"
#include "nav/io/file_bytes.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/csv_writer.h"
#include "nav/io/text/nmea.h"

namespace nav {
namespace {

constexpr int kRateHz = 40;
constexpr int kDurationS = 3600;
constexpr const char* kZeroCovariance = "(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)";

Column NumberColumn(const std::string& name, std::size_t rows) {
  Column column{name, Column::Kind::kNumber, {}, {}};
  column.numbers.reserve(rows);
  return column;
}

Column TextColumn(const std::string& name, std::size_t rows) {
  Column column{name, Column::Kind::kText, {}, {}};
  column.texts.reserve(rows);
  return column;
}

// A car driving circles: yaw turning at 0.2 rad/s, noisy sensors, VN-100 digit layout.
MessageTable SyntheticImuTable(std::size_t rows) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  MessageTable table;
  table.topic = "imu";
  std::vector<Column> c;
  for (const char* prefix : {"header", "imu.header"}) {
    c.push_back(NumberColumn(std::string(prefix) + ".seq", rows));
    c.push_back(NumberColumn(std::string(prefix) + ".stamp.secs", rows));
    c.push_back(NumberColumn(std::string(prefix) + ".stamp.nsecs", rows));
    c.push_back(TextColumn(std::string(prefix) + ".frame_id", rows));
  }
  for (const char* axis : {"x", "y", "z", "w"}) {
    c.push_back(NumberColumn(std::string("imu.orientation.") + axis, rows));
  }
  c.push_back(TextColumn("imu.orientation_covariance", rows));
  for (const char* axis : {"x", "y", "z"}) {
    c.push_back(NumberColumn(std::string("imu.angular_velocity.") + axis, rows));
  }
  c.push_back(TextColumn("imu.angular_velocity_covariance", rows));
  for (const char* axis : {"x", "y", "z"}) {
    c.push_back(NumberColumn(std::string("imu.linear_acceleration.") + axis, rows));
  }
  c.push_back(TextColumn("imu.linear_acceleration_covariance", rows));
  c.push_back(NumberColumn("mag_field.header.seq", rows));
  c.push_back(NumberColumn("mag_field.header.stamp.secs", rows));
  c.push_back(NumberColumn("mag_field.header.stamp.nsecs", rows));
  c.push_back(TextColumn("mag_field.header.frame_id", rows));
  for (const char* axis : {"x", "y", "z"}) {
    c.push_back(NumberColumn(std::string("mag_field.magnetic_field.") + axis, rows));
  }
  c.push_back(TextColumn("mag_field.magnetic_field_covariance", rows));
  c.push_back(TextColumn("VNYMR", rows));

  const TimeNs t0 = 1678937272727392196LL;
  for (std::size_t i = 0; i < rows; ++i) {
    const TimeNs stamp = t0 + static_cast<TimeNs>(i) * (kNanosPerSecond / kRateHz);
    const double t = static_cast<double>(i) / kRateHz;
    const double yaw = std::fmod(0.2 * t, 2.0 * kPi);
    VnymrSentence s;
    s.yaw_deg = std::round((yaw * kRadToDeg - 180.0) * 1e3) / 1e3;
    s.pitch_deg = std::round((2.8 + 0.1 * noise(rng)) * 1e3) / 1e3;
    s.roll_deg = std::round((1.5 + 0.1 * noise(rng)) * 1e3) / 1e3;
    const double mag[3] = {0.25 * std::cos(yaw), -0.25 * std::sin(yaw), 0.5};
    const double accel[3] = {0.47, -0.25 + 0.3, -9.75};
    const double gyro[3] = {0.0007, 0.0015, 0.2};
    for (int a = 0; a < 3; ++a) {
      s.mag_gauss[a] = std::round((mag[a] + 0.002 * noise(rng)) * 1e4) / 1e4;
      s.accel_mps2[a] = std::round((accel[a] + 0.02 * noise(rng)) * 1e3) / 1e3;
      s.gyro_radps[a] = std::round((gyro[a] + 0.001 * noise(rng)) * 1e6) / 1e6;
    }
    // Record time: bagpy's, 11 ms after the stamp with jitter, 7 decimals like bagpy writes.
    const TimeNs record = stamp + 11'000'000 + static_cast<TimeNs>(3e6 * std::fabs(noise(rng)));
    table.record_time_ns.push_back(record / 100 * 100);
    std::size_t k = 0;
    for (int h = 0; h < 2; ++h) {
      c[k++].numbers.push_back(static_cast<double>(2739 + i));
      c[k++].numbers.push_back(static_cast<double>(stamp / kNanosPerSecond));
      c[k++].numbers.push_back(h == 0 ? static_cast<double>(stamp % kNanosPerSecond)
                                      : static_cast<double>(stamp / kNanosPerSecond));
      c[k++].texts.push_back("imu1_frame");
    }
    const double half = -0.5 * yaw;  // a unit quaternion with full-precision components
    const double q[4] = {0.1 * std::sin(half), 0.05, std::sin(half), std::cos(half)};
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (const double v : q) c[k++].numbers.push_back(v / norm);
    c[k++].texts.push_back(kZeroCovariance);
    for (const double v : s.gyro_radps) c[k++].numbers.push_back(v);
    c[k++].texts.push_back(kZeroCovariance);
    for (const double v : s.accel_mps2) c[k++].numbers.push_back(v);
    c[k++].texts.push_back(kZeroCovariance);
    c[k++].numbers.push_back(static_cast<double>(38443 + i));
    c[k++].numbers.push_back(static_cast<double>(stamp / kNanosPerSecond));
    c[k++].numbers.push_back(static_cast<double>(stamp / kNanosPerSecond));
    c[k++].texts.push_back("imu1_frame");
    for (const double v : s.mag_gauss) c[k++].numbers.push_back(v);
    c[k++].texts.push_back(kZeroCovariance);
    c[k++].texts.push_back(FormatVnymr(s) + "\r\n");
  }
  table.columns = std::move(c);
  return table;
}

// The benchmark file, written once per process and removed at exit.
class BenchFile {
 public:
  BenchFile() {
    path_ = (std::filesystem::temp_directory_path() /
             ("nav_csv_bench_" + std::to_string(::getpid()) + ".csv"))
                .string();
    WriteCsvFile(path_, SyntheticImuTable(static_cast<std::size_t>(kRateHz) * kDurationS));
    size_ = std::filesystem::file_size(path_);
  }
  ~BenchFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  const std::string& path() const { return path_; }
  std::uintmax_t size() const { return size_; }

 private:
  std::string path_;
  std::uintmax_t size_ = 0;
};

const BenchFile& ImuFile() {
  static const BenchFile file;
  return file;
}

// Times `read` (the file's path -> its LogContents: mapping, reading, unmapping) on the 1-hour
// export; freeing the 144k rows is the caller's business, later, and not measured.
template <typename Read>
void TimeReading(benchmark::State& state, Read read) {
  const BenchFile& file = ImuFile();
  std::size_t rows = 0;
  for (auto _ : state) {
    auto contents = std::make_unique<LogContents>(read(file.path()));
    rows = contents->tables.front().size();
    benchmark::DoNotOptimize(contents.get());
    state.PauseTiming();
    contents.reset();
    state.ResumeTiming();
  }
  if (rows != static_cast<std::size_t>(kRateHz) * kDurationS) {
    state.SkipWithError("wrong row count");
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * file.size()));
  state.counters["file_MB"] = static_cast<double>(file.size()) / 1e6;
  state.counters["rows"] = static_cast<double>(rows);
}

void BM_ReadBagpyImuCsv(benchmark::State& state) {
  CsvReadOptions options;
  options.threads = static_cast<int>(state.range(0));
  TimeReading(state, [&options](const std::string& path) {
    const FileBytes bytes(path);
    return ReadCsv(bytes.view(), options);
  });
}
BENCHMARK(BM_ReadBagpyImuCsv)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()  // CPU of both threads
    ->UseRealTime();

void BM_ReadLogsBagpyImuCsv(benchmark::State& state) {
  LoadOptions options;
  options.csv_threads = static_cast<int>(state.range(0));
  TimeReading(state, [&options](const std::string& path) {
    return ReadLogs({path}, options, ColumnsRead::kForAssembly);
  });
}
BENCHMARK(BM_ReadLogsBagpyImuCsv)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()  // CPU of both threads
    ->UseRealTime();

std::vector<std::string> SampleSentences(bool gga) {
  const MessageTable table = SyntheticImuTable(1000);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < 1000; ++i) {
    if (!gga) {
      out.push_back(table.columns.back().texts[i]);
      continue;
    }
    GgaSentence fix;
    fix.utc_time_of_day_s = 12473.0 + static_cast<double>(i);
    fix.latitude_deg = 42.336946 + 1e-6 * static_cast<double>(i);
    fix.longitude_deg = -71.089605;
    fix.fix_quality = 2;
    fix.satellites = 12;
    fix.hdop = 1.18;
    fix.altitude_m = 13.9;
    fix.geoid_separation_m = -33.2;
    fix.dgps_station = "0000";
    out.push_back(FormatGpgga(fix) + "\r\n");
  }
  return out;
}

void BM_ParseVnymr(benchmark::State& state) {
  const std::vector<std::string> sentences = SampleSentences(false);
  std::size_t bytes = 0;
  for (const std::string& s : sentences) bytes += s.size();
  for (auto _ : state) {
    for (const std::string& s : sentences) {
      VnymrResult r = ParseVnymr(s);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * sentences.size()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
}
BENCHMARK(BM_ParseVnymr);

void BM_ParseGga(benchmark::State& state) {
  const std::vector<std::string> sentences = SampleSentences(true);
  for (auto _ : state) {
    for (const std::string& s : sentences) {
      GgaResult r = ParseGga(s);
      benchmark::DoNotOptimize(r);
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * sentences.size()));
}
BENCHMARK(BM_ParseGga);

}  // namespace
}  // namespace nav
