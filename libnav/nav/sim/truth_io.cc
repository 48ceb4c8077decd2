#include "nav/sim/truth_io.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include <Eigen/Geometry>

#include "nav/core/error.h"
#include "nav/core/time.h"
#include "nav/core/units.h"
#include "nav/sim/imu_model.h"

namespace nav::sim {
namespace {

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File Open(const std::string& path) {
  File file(std::fopen(path.c_str(), "w"));
  if (!file) throw FileError(path, "cannot open for writing");
  return file;
}

void Close(File file, const std::string& path) {
  const bool failed = std::ferror(file.get()) != 0;
  if (std::fclose(file.release()) != 0 || failed) throw FileError(path, "write failed");
}

void WriteVector(std::FILE* file, const char* key, const Eigen::Vector3d& v) {
  std::fprintf(file, "# %s = %.9g, %.9g, %.9g\n", key, v.x(), v.y(), v.z());
}

}  // namespace

void WriteTruthCsv(const std::string& path, const Truth& truth, std::size_t every) {
  if (every == 0) throw Error("truth: 'every' must be at least 1");
  File file = Open(path);
  const TruthConstants& c = truth.constants;
  std::FILE* f = file.get();
  std::fprintf(f, "# nav simulate ground truth (docs/simulator.md)\n");
  std::fprintf(f, "# seed = %llu\n", static_cast<unsigned long long>(c.seed));
  std::fprintf(f, "# origin_lat_deg = %.9f\n# origin_lon_deg = %.9f\n# origin_alt_m = %.3f\n",
               c.origin_latitude_deg, c.origin_longitude_deg, c.origin_altitude_m);
  WriteVector(f, "lever_arm_m", c.lever_arm_m);
  std::fprintf(f, "# x_c_m = %.9g\n", c.lever_arm_m.x());
  std::fprintf(f, "# mount_roll_deg = %.9g\n# mount_pitch_deg = %.9g\n# mount_yaw_deg = %.9g\n",
               c.mount_roll_rad * kRadToDeg, c.mount_pitch_rad * kRadToDeg,
               c.mount_yaw_rad * kRadToDeg);
  WriteVector(f, "accel_scale", c.accel_scale);
  WriteVector(f, "gyro_scale", c.gyro_scale);
  WriteVector(f, "hard_iron_tesla", c.hard_iron_tesla);
  std::fprintf(f, "# soft_iron = %.9g, %.9g, %.9g; %.9g, %.9g, %.9g; %.9g, %.9g, %.9g\n",
               c.soft_iron(0, 0), c.soft_iron(0, 1), c.soft_iron(0, 2), c.soft_iron(1, 0),
               c.soft_iron(1, 1), c.soft_iron(1, 2), c.soft_iron(2, 0), c.soft_iron(2, 1),
               c.soft_iron(2, 2));
  WriteVector(f, "earth_field_enu_tesla", c.earth_field_enu_tesla);
  std::fprintf(f, "# declination_deg = %.9g\n# gravity_mps2 = %.9g\n# gps_latency_s = %.9g\n",
               c.declination_rad * kRadToDeg, c.gravity_mps2, c.gps_latency_s);
  std::fprintf(f, "# imu_rate_hz = %.9g\n# rows_every_nth_imu_sample = %zu\n", c.imu_rate_hz,
               every);
  std::fprintf(
      f,
      "time_ns,t_s,east_m,north_m,up_m,vel_east_mps,vel_north_mps,vel_up_mps,"
      "yaw_enu_rad,pitch_rad,roll_rad,speed_mps,forward_accel_mps2,omega_x_radps,omega_y_radps,"
      "omega_z_radps,omega_dot_z_radps2,accel_bias_x_mps2,accel_bias_y_mps2,"
      "accel_bias_z_mps2,gyro_bias_x_radps,gyro_bias_y_radps,gyro_bias_z_radps,"
      "mag_disturbance_x_tesla,mag_disturbance_y_tesla,mag_disturbance_z_tesla\n");
  const TimeNs t0 = truth.samples.empty() ? 0 : truth.samples.front().time_ns;
  for (std::size_t i = 0; i < truth.samples.size(); i += every) {
    const TruthSample& s = truth.samples[i];
    std::fprintf(
        f,
        "%lld,%.6f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.7f,%.7f,%.7f,%.5f,%.5f,%.7g,%.9g,%.9g,%.9g,"
        "%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.4g,%.4g,%.4g\n",
        static_cast<long long>(s.time_ns), NanosToSeconds(s.time_ns - t0), s.position_enu_m.x(),
        s.position_enu_m.y(), s.position_enu_m.z(), s.velocity_enu_mps.x(), s.velocity_enu_mps.y(),
        s.velocity_enu_mps.z(), s.yaw_enu_rad, s.pitch_rad, s.roll_rad, s.speed_mps,
        s.forward_accel_mps2, s.omega_radps.x(), s.omega_radps.y(), s.omega_radps.z(),
        s.omega_dot_radps2.z(), s.accel_bias_mps2.x(), s.accel_bias_mps2.y(), s.accel_bias_mps2.z(),
        s.gyro_bias_radps.x(), s.gyro_bias_radps.y(), s.gyro_bias_radps.z(),
        s.mag_disturbance_tesla.x(), s.mag_disturbance_tesla.y(), s.mag_disturbance_tesla.z());
  }
  Close(std::move(file), path);
}

void WriteTruthTum(const std::string& path, const Truth& truth, std::size_t every) {
  if (every == 0) throw Error("truth: 'every' must be at least 1");
  File file = Open(path);
  std::fprintf(file.get(), "# timestamp tx ty tz qx qy qz qw\n");
  for (std::size_t i = 0; i < truth.samples.size(); i += every) {
    const TruthSample& s = truth.samples[i];
    const Eigen::Quaterniond q = Eigen::AngleAxisd(s.yaw_enu_rad, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(-s.pitch_rad, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(s.roll_rad, Eigen::Vector3d::UnitX());
    std::fprintf(file.get(), "%lld.%09lld %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                 static_cast<long long>(s.time_ns / kNanosPerSecond),
                 static_cast<long long>(s.time_ns % kNanosPerSecond), s.position_enu_m.x(),
                 s.position_enu_m.y(), s.position_enu_m.z(), q.x(), q.y(), q.z(), q.w());
  }
  Close(std::move(file), path);
}

void WriteGpsTruthCsv(const std::string& path, const Truth& truth) {
  File file = Open(path);
  std::fprintf(file.get(),
               "time_ns,true_east_m,true_north_m,true_up_m,error_east_m,error_north_m,"
               "error_up_m,outlier\n");
  for (const GpsTruth& g : truth.gps) {
    std::fprintf(file.get(), "%lld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d\n",
                 static_cast<long long>(g.time_ns), g.true_enu_m.x(), g.true_enu_m.y(),
                 g.true_enu_m.z(), g.error_enu_m.x(), g.error_enu_m.y(), g.error_enu_m.z(),
                 g.outlier ? 1 : 0);
  }
  Close(std::move(file), path);
}

}  // namespace nav::sim

namespace nav::sim {
namespace {

std::vector<double> SplitNumbers(const std::string& text, const std::string& path,
                                 std::uint64_t line) {
  std::vector<double> values;
  std::string cleaned = text;
  for (char& c : cleaned) {
    if (c == ',' || c == ';') c = ' ';
  }
  std::istringstream in(cleaned);
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      throw FileErrorAtLine(path, line, "expected a number, got '" + token + "'");
    }
    values.push_back(value);
  }
  return values;
}

// One '# key = value' line into the constants (unknown keys are ignored).
void ReadConstant(const std::string& key, const std::vector<double>& v, const std::string& path,
                  std::uint64_t line, TruthConstants* c) {
  auto need = [&](std::size_t n) {
    if (v.size() != n) {
      throw FileErrorAtLine(path, line,
                            "constant '" + key + "': expected " + std::to_string(n) + " values");
    }
  };
  auto vec3 = [&](Eigen::Vector3d* out) { need(3), *out = Eigen::Vector3d(v[0], v[1], v[2]); };
  if (key == "seed") need(1), c->seed = static_cast<std::uint64_t>(v[0]);
  if (key == "origin_lat_deg") need(1), c->origin_latitude_deg = v[0];
  if (key == "origin_lon_deg") need(1), c->origin_longitude_deg = v[0];
  if (key == "origin_alt_m") need(1), c->origin_altitude_m = v[0];
  if (key == "lever_arm_m") vec3(&c->lever_arm_m);
  if (key == "mount_roll_deg") need(1), c->mount_roll_rad = v[0] * kDegToRad;
  if (key == "mount_pitch_deg") need(1), c->mount_pitch_rad = v[0] * kDegToRad;
  if (key == "mount_yaw_deg") need(1), c->mount_yaw_rad = v[0] * kDegToRad;
  if (key == "accel_scale") vec3(&c->accel_scale);
  if (key == "gyro_scale") vec3(&c->gyro_scale);
  if (key == "hard_iron_tesla") vec3(&c->hard_iron_tesla);
  if (key == "earth_field_enu_tesla") vec3(&c->earth_field_enu_tesla);
  if (key == "declination_deg") need(1), c->declination_rad = v[0] * kDegToRad;
  if (key == "gravity_mps2") need(1), c->gravity_mps2 = v[0];
  if (key == "gps_latency_s") need(1), c->gps_latency_s = v[0];
  if (key == "imu_rate_hz") need(1), c->imu_rate_hz = v[0];
  if (key == "soft_iron") {
    need(9);
    c->soft_iron << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  }
}

}  // namespace

Truth ReadTruthCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open for reading");
  Truth truth;
  std::string text;
  std::uint64_t line = 0;
  std::map<std::string, std::size_t> column;
  const char* const kNeeded[] = {"time_ns",           "east_m",
                                 "north_m",           "up_m",
                                 "yaw_enu_rad",       "pitch_rad",
                                 "roll_rad",          "speed_mps",
                                 "accel_bias_x_mps2", "accel_bias_y_mps2",
                                 "accel_bias_z_mps2", "gyro_bias_x_radps",
                                 "gyro_bias_y_radps", "gyro_bias_z_radps"};
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty()) continue;
    if (text[0] == '#') {
      const auto eq = text.find('=');
      if (eq == std::string::npos) continue;  // the title line
      std::string key = text.substr(1, eq - 1);
      key.erase(0, key.find_first_not_of(' '));
      key.erase(key.find_last_not_of(' ') + 1);
      ReadConstant(key, SplitNumbers(text.substr(eq + 1), path, line), path, line,
                   &truth.constants);
      continue;
    }
    if (column.empty()) {  // the header
      std::istringstream header(text);
      std::string name;
      for (std::size_t i = 0; std::getline(header, name, ','); ++i) column[name] = i;
      for (const char* needed : kNeeded) {
        if (!column.count(needed)) {
          throw FileErrorAtLine(path, line, std::string("header has no column '") + needed + "'");
        }
      }
      continue;
    }
    const std::vector<double> v = SplitNumbers(text, path, line);
    if (v.size() != column.size()) {
      throw FileErrorAtLine(
          path, line,
          "expected " + std::to_string(column.size()) + " fields, got " + std::to_string(v.size()));
    }
    auto at = [&](const char* name) { return v[column.at(name)]; };
    // Optional (older files lack them): zero when absent.
    const bool has_disturbance = column.count("mag_disturbance_x_tesla") &&
                                 column.count("mag_disturbance_y_tesla") &&
                                 column.count("mag_disturbance_z_tesla");
    TruthSample s;
    // time_ns exactly (a double would round it to ~0.3 us).
    s.time_ns = column.at("time_ns") == 0 ? std::stoll(text.substr(0, text.find(',')))
                                          : static_cast<TimeNs>(std::llround(at("time_ns")));
    s.position_enu_m = {at("east_m"), at("north_m"), at("up_m")};
    s.yaw_enu_rad = at("yaw_enu_rad");
    s.pitch_rad = at("pitch_rad");
    s.roll_rad = at("roll_rad");
    s.speed_mps = at("speed_mps");
    s.accel_bias_mps2 = {at("accel_bias_x_mps2"), at("accel_bias_y_mps2"), at("accel_bias_z_mps2")};
    s.gyro_bias_radps = {at("gyro_bias_x_radps"), at("gyro_bias_y_radps"), at("gyro_bias_z_radps")};
    if (has_disturbance) {
      s.mag_disturbance_tesla = {at("mag_disturbance_x_tesla"), at("mag_disturbance_y_tesla"),
                                 at("mag_disturbance_z_tesla")};
    }
    truth.samples.push_back(s);
  }
  if (column.empty()) throw FileError(path, "no header line: not a nav truth.csv");
  const TruthConstants& c = truth.constants;
  truth.constants.mount = MountRotation(c.mount_roll_rad, c.mount_pitch_rad, c.mount_yaw_rad);
  return truth;
}

}  // namespace nav::sim
