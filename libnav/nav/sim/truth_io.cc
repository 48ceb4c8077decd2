#include "nav/sim/truth_io.h"

#include <cstdio>
#include <memory>

#include <Eigen/Geometry>

#include "nav/core/error.h"
#include "nav/core/time.h"
#include "nav/core/units.h"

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
