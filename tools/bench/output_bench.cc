// Writing the output files (nav/output/table_writer.h) of a 1-hour 40 Hz drive: the closed
// form's series files (144,000 rows each) through the one writer (shortest round-trip
// std::to_chars into a 1 MiB buffer) against fprintf("%.10g") per value, the path those files took
// before; and every file nav closed-form writes (metrics::WriteClosedFormFiles).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "common/synthetic_drive.h"
#include "nav/closed_form/pipeline.h"
#include "nav/metrics/closed_form_metrics.h"
#include "nav/metrics/closed_form_output.h"
#include "nav/output/table_writer.h"

namespace {

namespace fs = std::filesystem;

struct HourResult {
  nav::closed_form::ClosedFormResult result;
  nav::metrics::MetricsTable metrics;
  std::string dir;
};

const HourResult& Hour() {
  static const HourResult hour = [] {
    nav::testing::SyntheticOptions o;
    o.hard_iron = Eigen::Vector2d(15e-6, -8e-6);
    o.mag_noise_tesla = 0.1e-6;
    o.accel_noise_mps2 = 0.03;
    o.gyro_noise_radps = 0.002;
    o.gps_noise_m = 0.3;
    const nav::testing::SyntheticDrive circles = nav::testing::MakeCircles(o);
    const nav::testing::SyntheticDrive drive =
        nav::testing::MakeSyntheticDrive(nav::testing::CityDrive(60.0), o);
    HourResult h;
    nav::closed_form::ClosedFormPipeline({}).Run(&circles.drive, drive.drive, &h.result);
    h.metrics = nav::metrics::EvaluateClosedForm(h.result, {});
    h.dir =
        (fs::temp_directory_path() / ("nav_output_bench_" + std::to_string(::getpid()))).string();
    fs::create_directories(h.dir);
    return h;
  }();
  return hour;
}

// The four IMU-rate series files of nav closed-form: yaw, forward velocity, lateral, dead
// reckoning (t_s and 7, 10, 6, 6 columns).
struct Series {
  const char* name;
  std::vector<const std::vector<double>*> columns;
};

std::vector<Series> SeriesFiles(const nav::closed_form::ClosedFormResult& r) {
  const auto& v = r.forward_velocity;
  const auto& dr = r.dead_reckoning;
  return {
      {"yaw.csv",
       {&r.imu.t_s, &r.mag_yaw.raw_yaw_enu_rad, &r.mag_yaw.calibrated_yaw_enu_rad, &r.gyro_yaw_rad,
        &r.complementary.yaw_enu_rad, &r.complementary.gyro_part_rad, &r.complementary.mag_part_rad,
        &r.onboard_yaw_rad}},
      {"forward_velocity.csv",
       {&r.imu.t_s, &r.imu.accel_x_mps2, &v.accel_aligned_mps2, &v.accel_corrected_mps2,
        &v.speed_raw_mps, &v.speed_offset_mps, &v.speed_mps, &v.speed_mps,
        &r.stationary.accel_std_mps2, &r.stationary.gyro_std_radps, &r.stationary.gps_speed_mps}},
      {"lateral.csv",
       {&r.imu.t_s, &r.imu.gyro_z_radps, &v.speed_mps, &r.lateral.omega_xdot_mps2,
        &r.imu.accel_y_mps2, &r.lateral.omega_dot_radps2, &r.lever_arm.x_c_samples_m}},
      {"dead_reckoning.csv",
       {&r.imu.t_s, &dr.ve_mps, &dr.vn_mps, &dr.east_m, &dr.north_m, &dr.east_aligned_m,
        &dr.north_aligned_m}}};
}

// The former path: fputs of the header, fprintf("%.10g") per value, "nan" for non-finite.
void WritePrintf(const std::string& path, const nav::output::FileSpec& spec,
                 const std::vector<const std::vector<double>*>& columns) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "w"), &std::fclose);
  std::FILE* f = file.get();
  for (std::size_t c = 0; c < spec.columns.size(); ++c) {
    std::fputs(std::string(spec.columns[c].name).c_str(), f);
    std::fputc(c + 1 < spec.columns.size() ? ',' : '\n', f);
  }
  std::size_t rows = 0;
  for (const auto* column : columns) rows = std::max(rows, column->size());
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const double v = r < columns[c]->size() ? (*columns[c])[r] : NAN;
      if (std::isfinite(v)) {
        std::fprintf(f, "%.10g", v);
      } else {
        std::fputs("nan", f);
      }
      std::fputc(c + 1 < columns.size() ? ',' : '\n', f);
    }
  }
}

void Count(benchmark::State& state, const std::vector<Series>& files) {
  std::size_t bytes = 0, values = 0;
  for (const Series& s : files) {
    bytes += fs::file_size(fs::path(Hour().dir) / s.name);
    values += s.columns.size() * s.columns.front()->size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.counters["values"] = static_cast<double>(values);
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}

void BM_WriteSeriesHour40Hz_ToChars(benchmark::State& state) {
  const HourResult& h = Hour();
  const std::vector<Series> files = SeriesFiles(h.result);
  for (auto _ : state) {
    for (const Series& s : files) nav::output::WriteSeriesCsv(h.dir, s.name, s.columns);
  }
  Count(state, files);
}
BENCHMARK(BM_WriteSeriesHour40Hz_ToChars)->Unit(benchmark::kMillisecond);

void BM_WriteSeriesHour40Hz_Printf(benchmark::State& state) {
  const HourResult& h = Hour();
  const std::vector<Series> files = SeriesFiles(h.result);
  for (auto _ : state) {
    for (const Series& s : files) {
      WritePrintf((fs::path(h.dir) / s.name).string(), nav::output::OutputFile(s.name), s.columns);
    }
  }
  Count(state, files);
}
BENCHMARK(BM_WriteSeriesHour40Hz_Printf)->Unit(benchmark::kMillisecond);

// Every file of nav closed-form (13 files) for the hour drive, on 1 or 2 writing threads (the
// argument; CPU time is the calling thread's only, so compare wall times).
void BM_WriteClosedFormFilesHour40Hz(benchmark::State& state) {
  const HourResult& h = Hour();
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        nav::metrics::WriteClosedFormFiles(h.result, h.metrics, h.dir, threads));
  }
}
BENCHMARK(BM_WriteClosedFormFilesHour40Hz)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
