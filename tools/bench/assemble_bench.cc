// AssembleDrive and LoadDrive on a 1-hour drive: 40 Hz lab4_driver/Vectornav IMU (decoded fields
// and $VNYMR sentences, cross-checked) and 1 Hz gps_msg, built with DriveToTables.
// BM_LoadDriveOneHourBagpyExport/threads loads the same drive written as a bagpy CSV export
// shaped like the real ones (nav::sim::WriteDriveFiles with the quirks bytes-repr, csv-crlf and
// csv-covariance-tuples: 62 IMU columns, quoted tuples, b'$VNYMR...\r\n' sentences, CR/LF
// line ends), on 1 or 2 threads (LoadOptions::csv_threads).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "nav/geo/geodesy.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/assembly/load.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/sim/drive_files.h"

namespace nav {
namespace {

constexpr int kImuSamples = 3600 * 40;

Drive HourDrive() {
  Drive drive;
  const TimeNs t0 = 1679683297 * kNanosPerSecond;
  for (int i = 0; i < kImuSamples; ++i) {
    ImuSample s;
    s.time_ns = t0 + TimeNs{i} * 25'000'000;
    const double yaw = 0.1 * std::sin(i * 1e-3);
    s.accel_mps2 = {0.3 * std::sin(i * 0.01), 0.2, 9.81};
    s.gyro_radps = {0.001, -0.002, 0.1 * std::cos(i * 1e-3)};
    s.mag_tesla = {20e-6 * std::cos(yaw), -20e-6 * std::sin(yaw), -45e-6};
    s.onboard.yaw_enu_rad = yaw;
    s.onboard.pitch_rad = 0.01;
    s.onboard.roll_rad = 0.0;
    drive.imu.samples.push_back(s);
  }
  for (int i = 0; i < 3600; ++i) {
    GpsFix f;
    f.time_ns = t0 + i * kNanosPerSecond;
    f.latitude_deg = 42.33 + 1e-5 * i;
    f.longitude_deg = -71.08;
    f.altitude_m = 14;
    f.hdop = 1.1;
    const UtmCoordinate utm = LatLonToUtm(f.latitude_deg, f.longitude_deg);
    f.utm_easting_m = utm.easting_m;
    f.utm_northing_m = utm.northing_m;
    f.utm_zone = utm.zone;
    drive.gps.fixes.push_back(f);
  }
  return drive;
}

void BM_AssembleDriveOneHour(benchmark::State& state) {
  LogContents contents;
  contents.files = {"drive"};
  contents.format = "tables";
  contents.tables = DriveToTables(HourDrive());
  for (auto _ : state) {
    Drive drive = AssembleDrive(contents, {});
    benchmark::DoNotOptimize(drive.imu.samples.data());
  }
  state.SetItemsProcessed(state.iterations() * kImuSamples);
}
BENCHMARK(BM_AssembleDriveOneHour)->Unit(benchmark::kMillisecond);

void BM_LoadDriveOneHourRos1Bag(benchmark::State& state) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "nav_bench_assemble_hour.bag").string();
  WriteRos1BagFile(path, DriveToTables(HourDrive()));
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    Drive drive = LoadDrive({path}, {});
    benchmark::DoNotOptimize(drive.imu.samples.data());
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  std::filesystem::remove(path);
}
BENCHMARK(BM_LoadDriveOneHourRos1Bag)->Unit(benchmark::kMillisecond);

void BM_LoadDriveOneHourBagpyExport(benchmark::State& state) {
  sim::DriveFileOptions files;
  files.format = "csv";
  files.directory = (std::filesystem::temp_directory_path() / "nav_bench_bagpy_export").string();
  files.name = "hour";
  files.quirks = {"bytes-repr", "csv-crlf", "csv-covariance-tuples"};
  const std::vector<std::string> paths = sim::WriteDriveFiles(HourDrive(), files);
  std::int64_t bytes = 0;
  for (const std::string& path : paths) {
    bytes += static_cast<std::int64_t>(std::filesystem::file_size(path));
  }
  LoadOptions options;
  options.csv_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    Drive drive = LoadDrive(paths, options);
    benchmark::DoNotOptimize(drive.imu.samples.data());
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  std::filesystem::remove_all(files.directory);
}
BENCHMARK(BM_LoadDriveOneHourBagpyExport)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->MeasureProcessCPUTime()  // CPU of both threads
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nav
