// Benchmarks at scale (docs/benchmarks-history.md, "Scale: every stage on 10 min to 24 h"): every
// stage on simulated drives of 10 min, 1 h, 4 h and 24 h at 40 Hz and 1 h at 200 Hz, with peak
// memory, and the physical-limit references (cat of the same file, one streaming pass over the
// pipeline's bytes, the smoother's Jacobian / linear-solver split and its linear-solver settings).
//
//   ./build/tools/bench/nav_bench --benchmark_filter='BM_Scale/'           every stage, every size
//   ./build/tools/bench/nav_bench --benchmark_filter='BM_Scale/.*/1h_40Hz'  one size
//   tools/bench/run_benchmarks.sh build scale                              the same, with a summary
//
// Names are BM_Scale/<stage>/<size> and BM_JointSolver/<setting>/<size>. Generated drives are
// simulated once per size (kept in memory while that size's benchmarks run: they are registered
// size after size) and their files are written once into a cache folder ($NAV_BENCH_CACHE, else
// <temp>/nav_bench_cache), reused by later runs (delete the folder to regenerate).
//
// Peak memory: before each benchmark the process' peak resident set is reset to its current
// resident set (writing "5" to /proc/self/clear_refs), then VmHWM of /proc/self/status is read
// after the timed iterations: peak_rss_MB is the process' peak during the benchmark,
// peak_extra_MB that minus the resident set before it (the stage's own working memory: inputs
// prepared before the timed loop, e.g. the cached Drive, are not counted; malloc_trim first returns
// freed heap memory, which the stage would otherwise reuse without raising the resident set).
// Where clear_refs cannot be written, peak_reset = 0 and the figures are the process' lifetime
// peak (getrusage).
#include <benchmark/benchmark.h>
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/core/time.h"
#include "nav/geo/geodesy.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/assembly/load.h"
#include "nav/signal/signal.h"
#include "nav/sim/drive_files.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "nav/solvers/accel_bias.h"
#include "nav/solvers/joint_smoother.h"
#include "nav/solvers/lever_arm.h"
#include "nav/solvers/mag_calibration.h"
#include "nav/solvers/yaw_smoother.h"
#include "solver_counters.h"
#include "sweep.h"

namespace {

namespace fs = std::filesystem;

struct DriveSize {
  const char* name;
  double hours;
  double rate_hz;
};
constexpr DriveSize kSizes[] = {{"10min_40Hz", 1.0 / 6.0, 40.0},
                                {"1h_40Hz", 1.0, 40.0},
                                {"4h_40Hz", 4.0, 40.0},
                                {"24h_40Hz", 24.0, 40.0},
                                {"1h_200Hz", 1.0, 200.0}};
constexpr int kSizeCount = static_cast<int>(sizeof(kSizes) / sizeof(kSizes[0]));

// ---- Peak memory ---------------------------------------------------------------------------

// A field of /proc/self/status in kB ("VmRSS", "VmHWM"); -1 when absent.
long StatusKb(const std::string& field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.compare(0, field.size() + 1, field + ":") == 0) {
      return std::strtol(line.c_str() + field.size() + 1, nullptr, 10);
    }
  }
  return -1;
}

class PeakMemory {
 public:
  PeakMemory() {
    malloc_trim(0);  // freed heap memory back to the system, so it is not reused unseen
    std::ofstream clear("/proc/self/clear_refs");
    clear << "5";  // resets VmHWM to the current VmRSS (Linux >= 4.0)
    clear.flush();
    reset_ = static_cast<bool>(clear);
    start_kb_ = StatusKb("VmRSS");
  }
  void Report(benchmark::State& state) const {
    long peak_kb = StatusKb("VmHWM");
    if (peak_kb < 0) {
      rusage usage{};
      getrusage(RUSAGE_SELF, &usage);
      peak_kb = usage.ru_maxrss;
    }
    state.counters["peak_rss_MB"] = static_cast<double>(peak_kb) * 1024.0 / 1e6;
    state.counters["peak_extra_MB"] =
        static_cast<double>(std::max(0L, peak_kb - start_kb_)) * 1024.0 / 1e6;
    state.counters["peak_reset"] = reset_ ? 1.0 : 0.0;
  }

 private:
  bool reset_ = false;
  long start_kb_ = 0;
};

// ---- Drives --------------------------------------------------------------------------------

// A 2.2 km city block with turns, a roundabout and two stops (~200 s a lap), driven as many laps
// as the duration needs.
std::string CityLoop(double hours) {
  const int laps = static_cast<int>(std::ceil(hours * 3600.0 / 150.0)) + 1;
  return "speed 13\nstraight 400\nturn left 12 90\nstraight 250\nstop 20\nturn right 15 90\n"
         "straight 300\nroundabout 14 90\nstraight 350\nturn left 10 90\nstop 15\n"
         "straight 300\nturn left 20 90\nstraight 150\nturn left 12 90\nstraight 100\nlaps " +
         std::to_string(laps) + "\n";
}

// The simulated Drive of one size (the truth is dropped). One size is kept at a time.
const nav::Drive& DriveOf(int size) {
  static int cached_size = -1;
  static std::unique_ptr<nav::Drive> cached;
  if (cached_size != size) {
    cached.reset();
    const DriveSize& s = kSizes[size];
    nav::sim::SimulationConfig config;
    config.seed = 5;
    config.raw_sentences = false;
    config.imu.rate_hz = s.rate_hz;
    config.duration_s = s.hours * 3600.0;
    nav::sim::SimulatedDrive sim =
        nav::sim::Simulate(config, nav::sim::ParseRouteText(CityLoop(s.hours), "city-loop", 13.0));
    cached = std::make_unique<nav::Drive>(std::move(sim.drive));
    cached_size = size;
  }
  return *cached;
}

fs::path CacheDir() {
  const char* env = std::getenv("NAV_BENCH_CACHE");
  const fs::path dir = env != nullptr && *env != '\0'
                           ? fs::path(env)
                           : fs::temp_directory_path() / "nav_bench_cache";
  fs::create_directories(dir);
  return dir;
}

// The NMEA text log of a drive: "<unix seconds> <sentence>" lines of $VNYMR and $GPGGA in time
// order, as a serial logger writes them.
void WriteNmeaLog(const nav::Drive& drive, const std::string& path) {
  nav::DriveTablesOptions options;
  options.gps_sentence_column = true;
  const std::vector<nav::MessageTable> tables = nav::DriveToTables(drive, options);
  struct Stream {
    const std::vector<nav::TimeNs>* times = nullptr;
    const std::vector<std::string>* sentences = nullptr;
    std::size_t next = 0;
  };
  std::vector<Stream> streams;
  for (const nav::MessageTable& table : tables) {
    for (const nav::Column& column : table.columns) {
      if (column.kind == nav::Column::Kind::kText && !column.texts.empty() &&
          nav::StartsWith(column.texts.front(), "$")) {
        streams.push_back({&table.record_time_ns, &column.texts, 0});
      }
    }
  }
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (out == nullptr) throw nav::Error("cannot write " + path);
  char stamp[32];
  for (;;) {
    Stream* first = nullptr;
    for (Stream& s : streams) {
      if (s.next < s.times->size() &&
          (first == nullptr || (*s.times)[s.next] < (*first->times)[first->next])) {
        first = &s;
      }
    }
    if (first == nullptr) break;
    const nav::TimeNs t = (*first->times)[first->next];
    std::snprintf(stamp, sizeof(stamp), "%lld.%03lld ",
                  static_cast<long long>(t / nav::kNanosPerSecond),
                  static_cast<long long>(t % nav::kNanosPerSecond / 1'000'000));
    std::string sentence = (*first->sentences)[first->next++];
    while (!sentence.empty() && (sentence.back() == '\n' || sentence.back() == '\r')) {
      sentence.pop_back();
    }
    std::fputs(stamp, out);
    std::fputs(sentence.c_str(), out);
    std::fputc('\n', out);
  }
  if (std::fclose(out) != 0) throw nav::Error("cannot write " + path);
}

// The files of one size in one format (bag: uncompressed ROS1 bag; mcap: zstd chunks; db3:
// rosbag2 folder; csv: bagpy IMU + GPS exports; nmea: text log), written once into the cache.
std::vector<std::string> DriveFiles(int size, const std::string& format) {
  const fs::path dir = CacheDir() / (std::string(kSizes[size].name) + "_" + format);
  const fs::path manifest = dir / "files.txt";
  std::vector<std::string> paths;
  if (fs::exists(manifest)) {
    std::ifstream in(manifest);
    for (std::string line; std::getline(in, line);) paths.push_back(line);
    return paths;
  }
  fs::remove_all(dir);
  fs::create_directories(dir);
  const nav::Drive& drive = DriveOf(size);
  if (format == "nmea") {
    paths.push_back((dir / "drive.log").string());
    WriteNmeaLog(drive, paths.back());
  } else {
    nav::sim::DriveFileOptions options;
    options.format = format;
    options.directory = dir.string();
    options.bag_compression = "none";
    paths = nav::sim::WriteDriveFiles(drive, options);
  }
  std::ofstream out(manifest.string() + ".tmp");
  for (const std::string& p : paths) out << p << "\n";
  out.close();
  fs::rename(manifest.string() + ".tmp", manifest);  // complete only once every file is written
  return paths;
}

// Bytes of the files (a folder counts its regular files).
std::uintmax_t FileBytes(const std::vector<std::string>& paths) {
  std::uintmax_t bytes = 0;
  for (const std::string& p : paths) {
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) bytes += e.file_size();
      }
    } else {
      bytes += fs::file_size(p);
    }
  }
  return bytes;
}

// The regular files of paths (folders expanded), for cat.
std::string CatArguments(const std::vector<std::string>& paths) {
  std::string args;
  for (const std::string& p : paths) {
    std::vector<std::string> files;
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p)) {
        if (e.is_regular_file()) files.push_back(e.path().string());
      }
    } else {
      files.push_back(p);
    }
    for (const std::string& f : files) args += " '" + f + "'";
  }
  return args;
}

void SetSize(benchmark::State& state, int size, std::size_t imu_samples) {
  state.SetLabel(kSizes[size].name);
  state.counters["imu_samples"] = static_cast<double>(imu_samples);
  state.counters["hours"] = kSizes[size].hours;
}

// ---- Reading -------------------------------------------------------------------------------

void BM_Read(benchmark::State& state, int size, const std::string& format) {
  const std::vector<std::string> paths = DriveFiles(size, format);
  const std::uintmax_t bytes = FileBytes(paths);
  if (std::system(("cat" + CatArguments(paths) + " > /dev/null").c_str()) != 0) {  // page cache
    state.SkipWithError("cat failed");
  }
  const PeakMemory peak;
  std::size_t rows = 0;
  for (auto _ : state) {
    const nav::LogContents contents = nav::ReadLogs(paths, nav::LoadOptions{});
    rows = 0;
    for (const nav::MessageTable& table : contents.tables) rows += table.record_time_ns.size();
    benchmark::DoNotOptimize(contents.tables.data());
  }
  peak.Report(state);
  SetSize(state, size, DriveOf(size).imu.size());
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["messages"] = static_cast<double>(rows);
}

// The reference: cat of the same (cached) files to /dev/null, wall time (the child's CPU is not
// this process').
void BM_Cat(benchmark::State& state, int size, const std::string& format) {
  const std::vector<std::string> paths = DriveFiles(size, format);
  const std::uintmax_t bytes = FileBytes(paths);
  const std::string command = "cat" + CatArguments(paths) + " > /dev/null";
  if (std::system(command.c_str()) != 0) state.SkipWithError("cat failed");  // page cache
  for (auto _ : state) {
    if (std::system(command.c_str()) != 0) state.SkipWithError("cat failed");
  }
  SetSize(state, size, DriveOf(size).imu.size());
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
}

// ---- Closed form ---------------------------------------------------------------------------

// Every per-IMU-sample series of the result (what one pipeline run writes).
std::vector<const std::vector<double>*> SampleSeries(const nav::closed_form::ClosedFormResult& r) {
  return {&r.imu.t_s,
          &r.imu.accel_x_mps2,
          &r.imu.accel_y_mps2,
          &r.imu.accel_z_mps2,
          &r.imu.gyro_z_radps,
          &r.imu.gyro_norm_radps,
          &r.imu.mag_x_tesla,
          &r.imu.mag_y_tesla,
          &r.imu.onboard_yaw_enu_rad,
          &r.imu.onboard_pitch_rad,
          &r.mag_yaw.raw_yaw_enu_rad,
          &r.mag_yaw.calibrated_yaw_enu_rad,
          &r.mag_yaw.calibrated_x_tesla,
          &r.mag_yaw.calibrated_y_tesla,
          &r.gyro_yaw_rad,
          &r.complementary.yaw_enu_rad,
          &r.complementary.gyro_part_rad,
          &r.complementary.mag_part_rad,
          &r.onboard_yaw_rad,
          &r.stationary.accel_std_mps2,
          &r.stationary.gyro_std_radps,
          &r.stationary.gps_speed_mps,
          &r.forward_velocity.accel_aligned_mps2,
          &r.forward_velocity.accel_corrected_mps2,
          &r.forward_velocity.speed_raw_mps,
          &r.forward_velocity.speed_offset_mps,
          &r.forward_velocity.speed_mps,
          &r.lateral.omega_xdot_mps2,
          &r.lateral.omega_dot_radps2,
          &r.lever_arm.x_c_samples_m,
          &r.dead_reckoning.ve_mps,
          &r.dead_reckoning.vn_mps,
          &r.dead_reckoning.east_m,
          &r.dead_reckoning.north_m,
          &r.dead_reckoning.east_aligned_m,
          &r.dead_reckoning.north_aligned_m};
}

// The pipeline into a reused result (as a sweep runs it), loading excluded.
void BM_ClosedForm(benchmark::State& state, int size) {
  const nav::Drive& drive = DriveOf(size);
  nav::closed_form::ClosedFormOptions options;
  options.threads = 1;  // the CPU time measured is this thread's: compared with the one-pass bound
  const nav::closed_form::ClosedFormPipeline pipeline{options};
  const PeakMemory peak;
  nav::closed_form::ClosedFormResult result;
  for (auto _ : state) {
    pipeline.Run(nullptr, drive, &result);
    benchmark::DoNotOptimize(result.dead_reckoning.east_aligned_m.data());
  }
  peak.Report(state);
  SetSize(state, size, drive.imu.size());
  std::size_t written = 0;
  for (const auto* series : SampleSeries(result)) written += series->size() * sizeof(double);
  state.counters["series_written_MB"] = static_cast<double>(written) / 1e6;
}

// The memory-bandwidth bound of one pass: read every IMU sample of the Drive once (all its bytes)
// and write as many per-sample doubles as the pipeline's result holds, in one streaming loop.
void BM_ClosedFormBound(benchmark::State& state, int size) {
  const nav::Drive& drive = DriveOf(size);
  const std::size_t n = drive.imu.size();
  nav::closed_form::ClosedFormResult sizing;
  nav::closed_form::ClosedFormPipeline(nav::closed_form::ClosedFormOptions{})
      .Run(nullptr, drive, &sizing);
  const std::size_t series = SampleSeries(sizing).size();
  sizing = nav::closed_form::ClosedFormResult{};
  std::vector<std::vector<double>> out(series, std::vector<double>(n));
  std::vector<double*> columns;
  for (auto& column : out) columns.push_back(column.data());
  const nav::ImuSample* samples = drive.imu.samples.data();
  for (auto _ : state) {
    for (std::size_t k = 0; k < n; ++k) {
      const nav::ImuSample& s = samples[k];
      const double v = s.accel_mps2.x() + s.accel_mps2.y() + s.accel_mps2.z() + s.gyro_radps.x() +
                       s.gyro_radps.y() + s.gyro_radps.z() + s.mag_tesla.x() + s.mag_tesla.y() +
                       s.mag_tesla.z() + s.onboard.yaw_enu_rad + s.onboard.pitch_rad +
                       s.onboard.roll_rad + static_cast<double>(s.time_ns);
      for (std::size_t c = 0; c < series; ++c) columns[c][k] = v;
    }
    benchmark::DoNotOptimize(columns.data());
    benchmark::ClobberMemory();
  }
  SetSize(state, size, n);
  const double bytes = static_cast<double>(n) * (sizeof(nav::ImuSample) + series * sizeof(double));
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
  state.counters["series"] = static_cast<double>(series);
  state.counters["pass_MB"] = bytes / 1e6;
}

// ---- Solver inputs -------------------------------------------------------------------------

// The series every Ceres problem takes, built as `nav optimise` builds them: the magnetometer
// yaw calibrated by the circle fit of the drive's own field (no circles recording), stops and
// forward speed from the closed-form pipeline, GPS in ENU about the first fix.
struct SolverInputs {
  int size = -1;
  double dt_s = 0.025;
  std::vector<Eigen::Vector2d> mag_xy_tesla;
  std::vector<double> t_s, gyro_z_radps, accel_x_mps2, accel_y_mps2, mag_yaw_enu_rad, speed_mps;
  std::vector<double> gyro_x_radps, gyro_y_radps;
  std::vector<bool> stationary;
  std::vector<nav::solvers::SpeedFix> gps_speed;
  std::vector<nav::solvers::PlanarGpsFix> gps;
};

const SolverInputs& InputsOf(int size) {
  static SolverInputs in;
  if (in.size == size) return in;
  in = SolverInputs{};
  const nav::Drive& drive = DriveOf(size);
  const auto& imu = drive.imu.samples;
  in.dt_s = 1.0 / kSizes[size].rate_hz;
  for (const auto& s : imu) in.mag_xy_tesla.push_back(s.mag_tesla.head<2>());
  const nav::solvers::MagCalibration2d calibration =
      nav::solvers::InitialCircleFit(in.mag_xy_tesla);
  const nav::TimeNs t0 = imu.front().time_ns;
  for (std::size_t k = 0; k < imu.size(); ++k) {
    in.t_s.push_back(nav::NanosToSeconds(imu[k].time_ns - t0));
    in.gyro_z_radps.push_back(imu[k].gyro_radps.z());
    in.accel_x_mps2.push_back(imu[k].accel_mps2.x());
    in.accel_y_mps2.push_back(imu[k].accel_mps2.y());
    in.gyro_x_radps.push_back(imu[k].gyro_radps.x());
    in.gyro_y_radps.push_back(imu[k].gyro_radps.y());
    in.mag_yaw_enu_rad.push_back(nav::solvers::CalibratedYawEnu(calibration, in.mag_xy_tesla[k]));
  }
  {
    nav::closed_form::ClosedFormResult cf;
    nav::closed_form::ClosedFormPipeline(nav::closed_form::ClosedFormOptions{})
        .Run(nullptr, drive, &cf);
    in.stationary = cf.stationary.stationary;
    in.speed_mps = cf.forward_velocity.speed_mps;
    for (std::size_t i = 0; i < cf.gps_velocity.t_s.size(); ++i) {
      if (cf.gps_velocity.dt_s[i] < 3.0) {
        in.gps_speed.push_back({cf.gps_velocity.t_s[i], cf.gps_velocity.speed_mps[i]});
      }
    }
  }
  const auto& first = drive.gps.fixes.front();
  const nav::LocalEnu enu(first.latitude_deg, first.longitude_deg, first.altitude_m);
  for (const auto& fix : drive.gps.fixes) {
    const Eigen::Vector3d p = enu.Forward(fix.latitude_deg, fix.longitude_deg, fix.altitude_m);
    in.gps.push_back({nav::NanosToSeconds(fix.time_ns - t0), p.head<2>(), fix.hdop});
  }
  in.size = size;
  return in;
}

constexpr double kHeadingOffsetRad = 14.0 * M_PI / 180.0;  // declination -14 deg, as nav optimise
constexpr int kKeyframeStride = 8;                         // nav optimise's default

void BM_MagFit(benchmark::State& state, int size) {
  const SolverInputs& in = InputsOf(size);
  nav::solvers::MagCalibrationOptions options;
  options.fit_type = nav::solvers::MagFitType::kSym;
  options.sample_interval_s = in.dt_s;
  const PeakMemory peak;
  for (auto _ : state) {
    const auto result = nav::solvers::FitMagEllipse(in.mag_xy_tesla, options);
    benchmark::DoNotOptimize(result);
  }
  peak.Report(state);
  SetSize(state, size, in.t_s.size());
}

void BM_AccelBias(benchmark::State& state, int size) {
  const SolverInputs& in = InputsOf(size);
  const nav::solvers::AccelBiasInput input{in.t_s, in.accel_x_mps2, in.stationary, in.gps_speed};
  nav::solvers::AccelBiasOptions options;
  options.keyframe_stride = kKeyframeStride;
  const PeakMemory peak;
  for (auto _ : state) {
    const auto result = nav::solvers::EstimateSpeedAndBias(input, options);
    benchmark::DoNotOptimize(result);
  }
  peak.Report(state);
  SetSize(state, size, in.t_s.size());
}

void BM_LeverArm(benchmark::State& state, int size) {
  const SolverInputs& in = InputsOf(size);
  const int half_window = std::max(1, static_cast<int>(std::lround(0.2 / in.dt_s)));
  nav::solvers::LeverArmOptions options;
  options.sample_interval_s = in.dt_s;
  const PeakMemory peak;
  for (auto _ : state) {
    const auto samples = nav::solvers::LeverArmSamplesFromSeries(
        in.t_s, in.gyro_z_radps, in.speed_mps, in.accel_y_mps2, half_window);
    const auto result = nav::solvers::EstimateLeverArm(samples, options);
    benchmark::DoNotOptimize(result);
  }
  peak.Report(state);
  SetSize(state, size, in.t_s.size());
}

void BM_YawSmoother(benchmark::State& state, int size) {
  const SolverInputs& in = InputsOf(size);
  const nav::solvers::YawSmootherInput input{in.t_s, in.gyro_z_radps, in.mag_yaw_enu_rad};
  nav::solvers::YawSmootherOptions options;
  options.keyframe_stride = kKeyframeStride;
  options.mag_sample_interval_s = in.dt_s;
  options.heading_offset_rad = kHeadingOffsetRad;
  const PeakMemory peak;
  for (auto _ : state) {
    const auto result = nav::solvers::SmoothYaw(input, options);
    benchmark::DoNotOptimize(result);
  }
  peak.Report(state);
  SetSize(state, size, in.t_s.size());
}

nav::solvers::JointSmootherInput JointInput(const SolverInputs& in) {
  // Every series the joint smoother uses: the full model (tilt states, lever arm, GPS delay).
  return {in.t_s, in.gyro_z_radps, in.accel_x_mps2, in.mag_yaw_enu_rad, in.stationary,
          in.gps, in.accel_y_mps2, in.gyro_x_radps, in.gyro_y_radps};
}

nav::solvers::JointSmootherOptions JointOptions(const SolverInputs& in) {
  nav::solvers::JointSmootherOptions options;
  options.keyframe_stride = kKeyframeStride;
  options.mag.sample_interval_s = in.dt_s;
  options.globals.heading_offset_initial_rad = kHeadingOffsetRad;
  // The solve only: covariances have their own benchmark (BM_JointSmootherCovariance).
  options.covariance.compute = false;
  return options;
}

struct SolverChoice {
  const char* name;
  const char* linear_solver;
  const char* backend;
  const char* trust_region;
};

// choice: null for the defaults; else the smoother's default settings with this linear solver,
// backend and trust-region strategy.
void RunJoint(benchmark::State& state, int size, const SolverChoice* choice) {
  const SolverInputs& in = InputsOf(size);
  const nav::solvers::JointSmootherInput input = JointInput(in);
  nav::solvers::JointSmootherOptions options = JointOptions(in);
  if (choice != nullptr) {
    options.solve.settings.linear_solver = choice->linear_solver;
    options.solve.settings.sparse_backend = choice->backend;
    options.solve.settings.trust_region = choice->trust_region;
  }
  const PeakMemory peak;
  ceres::Solver::Summary summary;
  for (auto _ : state) {
    const auto result = nav::solvers::SmoothDrive(input, options);
    summary = result.summary;
    benchmark::DoNotOptimize(result);
  }
  peak.Report(state);
  SetSize(state, size, in.t_s.size());
  nav::bench::SolverCounters(state, summary);
  state.counters["final_cost"] = summary.final_cost;
}

void BM_JointSmoother(benchmark::State& state, int size) { RunJoint(state, size, nullptr); }

// Linear-solver settings of the joint smoother (Ceres 2.1: the fill-reducing ordering is
// CHOLMOD's / Eigen's AMD for sparse normal Cholesky; sparse Schur first eliminates an
// independent set of parameter blocks found by Ceres). sparse_schur is not registered: on the
// 1-hour drive it grew to 17.6 GB resident and the kernel killed it (out of memory)
// (docs/benchmarks-history.md); dense solvers are out for 10^5 parameters. No thread variants:
// every solve evaluates on one thread (MakeSolverOptions, for determinism), so they would measure
// the same (docs/benchmarks-history.md has the 2-thread figures from before).
constexpr SolverChoice kSolverChoices[] = {
    {"snc_suitesparse_t1", "sparse_normal_cholesky", "suite_sparse", "levenberg_marquardt"},
    {"snc_eigen_t1", "sparse_normal_cholesky", "eigen_sparse", "levenberg_marquardt"},
    {"snc_suitesparse_t1_dogleg", "sparse_normal_cholesky", "suite_sparse", "dogleg"},
};

void BM_JointSolver(benchmark::State& state, int size, const SolverChoice& choice) {
  RunJoint(state, size, &choice);
}

// ---- Sweep ---------------------------------------------------------------------------------

// nav sweep: 10 closed-form runs (complementary-filter cutoff) over the drive's ROS1 bag on 2
// workers: loading once, every run with its metrics, the records and the merge.
void BM_Sweep(benchmark::State& state, int size) {
  const std::vector<std::string> bag = DriveFiles(size, "bag");
  const fs::path dir = CacheDir() / "sweep";
  fs::create_directories(dir);
  const std::string spec_path = (dir / "scale.spec").string();
  std::ofstream(spec_path) << "pipeline = closed-form\ndesign = grid\n[base]\n"
                              "cf-mode = first-order\n[vary]\ncf-cutoff = log:0.002:0.5:10\n"
                              "[drive.scale]\nlog = "
                           << bag.front() << "\n";
  const nav::sweep::SweepSpec spec = nav::sweep::ReadSpec(spec_path);
  nav::sweep::ExecuteOptions options;
  options.jobs = 2;
  options.progress = false;
  const PeakMemory peak;
  for (auto _ : state) {
    fs::remove_all(dir / "out");
    const nav::sweep::ExecuteSummary s = nav::sweep::Execute(spec, (dir / "out").string(), options);
    nav::sweep::Collect((dir / "out").string());
    if (s.done != 10) state.SkipWithError("not every run finished");
  }
  peak.Report(state);
  SetSize(state, size, DriveOf(size).imu.size());
  fs::remove_all(dir);
}

// ---- Registration: size after size, so one simulated drive is in memory at a time ----------

[[maybe_unused]] const bool kRegistered = [] {
  const char* const kFormats[] = {"bag", "mcap", "db3", "csv", "nmea"};
  for (int size = 0; size < kSizeCount; ++size) {
    const std::string suffix = std::string("/") + kSizes[size].name;
    auto add = [&](const std::string& name, auto function) {
      return benchmark::RegisterBenchmark(name.c_str(), function)->Unit(benchmark::kMillisecond);
    };
    for (const char* format : kFormats) {
      const std::string f = format;
      add("BM_Scale/read_" + f + suffix, [size, f](benchmark::State& s) { BM_Read(s, size, f); });
      add("BM_Scale/cat_" + f + suffix, [size, f](benchmark::State& s) {
        BM_Cat(s, size, f);
      })->UseRealTime();
    }
    add("BM_Scale/closed_form" + suffix, [size](benchmark::State& s) { BM_ClosedForm(s, size); });
    add("BM_Scale/closed_form_bound" + suffix,
        [size](benchmark::State& s) { BM_ClosedFormBound(s, size); });
    add("BM_Scale/mag_fit" + suffix, [size](benchmark::State& s) { BM_MagFit(s, size); });
    add("BM_Scale/accel_bias" + suffix, [size](benchmark::State& s) {
      BM_AccelBias(s, size);
    })->Iterations(1);
    add("BM_Scale/lever_arm" + suffix, [size](benchmark::State& s) { BM_LeverArm(s, size); });
    add("BM_Scale/yaw_smoother" + suffix, [size](benchmark::State& s) {
      BM_YawSmoother(s, size);
    })->Iterations(1);
    add("BM_Scale/joint_smoother" + suffix, [size](benchmark::State& s) {
      BM_JointSmoother(s, size);
    })->Iterations(1);
    add("BM_Scale/sweep_closed_form10" + suffix, [size](benchmark::State& s) { BM_Sweep(s, size); })
        ->UseRealTime()
        ->MeasureProcessCPUTime()
        ->Iterations(1);
    if (size == 1 || size == 2) {  // 1 h and 4 h at 40 Hz
      for (const SolverChoice& choice : kSolverChoices) {
        add(std::string("BM_JointSolver/") + choice.name + suffix,
            [size, &choice](benchmark::State& s) { BM_JointSolver(s, size, choice); })
            ->Iterations(1)
            ->UseRealTime()
            ->MeasureProcessCPUTime();
      }
    }
  }
  return true;
}();

}  // namespace
