#include "nav/io/assembly/drive_tables.h"

#include <cmath>
#include <cstdio>
#include <map>

#include "nav/core/units.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/text/nmea.h"

namespace nav {
namespace {

constexpr TimeNs kDayNs = 86400 * kNanosPerSecond;

double Finite(double value) { return std::isfinite(value) ? value : 0.0; }

// Collects rows column by column (every row sets the same columns, in any order) and hands the
// columns to the table in first-use order at the end.
class TableBuilder {
 public:
  void Number(const std::string& name, double value) {
    Get(name, Column::Kind::kNumber).numbers.push_back(value);
  }
  void Text(const std::string& name, const std::string& value) {
    Get(name, Column::Kind::kText).texts.push_back(value);
  }
  void Vector(const std::string& prefix, const Eigen::Vector3d& v) {
    Number(prefix + ".x", v.x());
    Number(prefix + ".y", v.y());
    Number(prefix + ".z", v.z());
  }
  // A std_msgs/Header: ROS1 seq + stamp.secs/.nsecs + frame_id, or ROS2 stamp.sec/.nanosec.
  void Header(const std::string& prefix, std::uint32_t seq, TimeNs t, const std::string& frame,
              bool ros2) {
    if (!ros2) Number(prefix + ".seq", seq);
    Number(prefix + (ros2 ? ".stamp.sec" : ".stamp.secs"),
           static_cast<double>(t / kNanosPerSecond));
    Number(prefix + (ros2 ? ".stamp.nanosec" : ".stamp.nsecs"),
           static_cast<double>(t % kNanosPerSecond));
    Text(prefix + ".frame_id", frame);
  }
  void MoveInto(MessageTable& table) {
    for (Column& column : columns_) table.columns.push_back(std::move(column));
    columns_.clear();
  }

 private:
  Column& Get(const std::string& name, Column::Kind kind) {
    auto it = index_.find(name);
    if (it != index_.end()) return columns_[it->second];
    index_[name] = columns_.size();
    columns_.push_back({name, kind, {}, {}});
    return columns_.back();
  }
  std::vector<Column> columns_;
  std::map<std::string, std::size_t> index_;
};

// The ROS2 students' driver types (ramirez-adr: imu_msg/msg/IMUmsg, gps_driver_msgs/msg/GpsMsg):
// ROS2 field names are lower case, so the raw sentence is `raw_imu_string` and GPS fields are
// lower case with utc, zone and letter as strings.
constexpr const char* kRos2ImuType = "imu_msg/IMUmsg";
constexpr const char* kRos2GpsType = "gps_driver_msgs/GpsMsg";

MessageRegistry Ros2Types() {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  registry.AddDefinition(kRos2ImuType,
                         "std_msgs/Header header\nsensor_msgs/Imu imu\n"
                         "sensor_msgs/MagneticField mag_field\nstring raw_imu_string\n",
                         "drive_tables");
  registry.AddDefinition(kRos2GpsType,
                         "std_msgs/Header header\nfloat64 latitude\nfloat64 longitude\n"
                         "float64 altitude\nfloat64 hdop\nfloat64 utm_easting\n"
                         "float64 utm_northing\nstring utc\nstring zone\nstring letter\n",
                         "drive_tables");
  return registry;
}

MessageTable NewTable(const std::string& topic, const std::string& type,
                      const DriveTablesOptions& o) {
  MessageTable table;
  table.source_file = o.source_file;
  table.topic = topic;
  if (o.ros2) {
    const MessageRegistry registry = Ros2Types();
    table.message_type = Ros2TypeName(type);
    table.message_definition = Ros2FullDefinition(registry, type);
  } else {
    table.message_type = type;
    const MessageRegistry registry = Ros1KnownTypes();
    if (registry.Find(type)) table.message_definition = registry.Ros1FullDefinition(type);
  }
  return table;
}

double MagScale(const std::string& unit) {
  if (unit == "gauss") return kTeslaToGauss;
  if (unit == "tesla") return 1.0;
  throw Error("drive tables: unknown magnetometer unit '" + unit + "': expected gauss or tesla");
}

// The inverse of OnboardFromVn100: the VN-100's heading, pitch, roll [deg] (NaN stays NaN).
Eigen::Vector3d Vn100Attitude(const OnboardAttitude& onboard, SensorMounting mounting) {
  double heading = YawEnuToCompassHeading(onboard.yaw_enu_rad);
  double pitch = onboard.pitch_rad, roll = onboard.roll_rad;
  if (mounting == SensorMounting::kBackwardFrd) {
    heading = WrapAngle(heading - kPi);
    pitch = -pitch;
    roll = -roll;
  }
  // Compass headings are reported in [-180, 180] by the VN-100.
  return {heading * kRadToDeg, pitch * kRadToDeg, roll * kRadToDeg};
}

// q = qz(yaw) qy(pitch) qx(roll) of the NED Euler angles (x, y, z, w); zeros when unknown.
Eigen::Vector4d QuaternionOf(const Eigen::Vector3d& ypr_deg) {
  if (!ypr_deg.allFinite()) return Eigen::Vector4d::Zero();
  const double y = ypr_deg.x() * kDegToRad / 2, p = ypr_deg.y() * kDegToRad / 2,
               r = ypr_deg.z() * kDegToRad / 2;
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(y), sy = std::sin(y);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}

std::string VnymrOf(const Eigen::Vector3d& ypr_deg, const Eigen::Vector3d& mag_gauss,
                    const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro) {
  VnymrSentence s;
  s.yaw_deg = Finite(ypr_deg.x());  // a Drive without onboard attitude writes zeros
  s.pitch_deg = Finite(ypr_deg.y());
  s.roll_deg = Finite(ypr_deg.z());
  for (int k = 0; k < 3; ++k) {
    s.mag_gauss[k] = Finite(mag_gauss[k]);
    s.accel_mps2[k] = accel[k];
    s.gyro_radps[k] = gyro[k];
  }
  return FormatVnymr(s) + "\r\n";
}

std::string GgaOf(const GpsFix& fix) {
  GgaSentence g;
  g.utc_time_of_day_s = NanosToSeconds(((fix.time_ns % kDayNs) + kDayNs) % kDayNs);
  g.latitude_deg = fix.latitude_deg;
  g.longitude_deg = fix.longitude_deg;
  g.fix_quality = fix.fix_quality < 0 ? 1 : fix.fix_quality;
  g.satellites = fix.satellites;
  g.hdop = fix.hdop;
  g.altitude_m = fix.altitude_m;
  return FormatGpgga(g) + "\r\n";
}

void ImuTables(const Drive& drive, const DriveTablesOptions& o, std::vector<MessageTable>& out) {
  const bool lab4 = o.layout == DriveTableLayout::kLab4;
  MessageTable imu = NewTable(
      o.imu_topic, lab4 ? (o.ros2 ? kRos2ImuType : "lab4_driver/Vectornav") : "sensor_msgs/Imu", o);
  MessageTable mag = NewTable(o.mag_topic, "sensor_msgs/MagneticField", o);
  TableBuilder imu_rows, mag_rows;
  const Eigen::Matrix3d to_sensor = SensorToVehicleRotation(drive.metadata.mounting).transpose();
  const double mag_scale = MagScale(o.mag_unit);
  const bool have_raw = drive.imu.raw_sentences.size() == drive.imu.size();
  const std::string imu_prefix = lab4 ? "imu." : "";
  const std::string mag_prefix = lab4 ? "mag_field." : "";
  for (std::size_t i = 0; i < drive.imu.size(); ++i) {
    const ImuSample& s = drive.imu.samples[i];
    const auto seq = static_cast<std::uint32_t>(i);
    const Eigen::Vector3d accel = to_sensor * s.accel_mps2, gyro = to_sensor * s.gyro_radps;
    const Eigen::Vector3d mag_tesla = to_sensor * s.mag_tesla;
    const Eigen::Vector3d ypr = Vn100Attitude(s.onboard, drive.metadata.mounting);
    const Eigen::Vector4d q = QuaternionOf(ypr);
    if (lab4) imu_rows.Header("header", seq, s.time_ns, "imu1_frame", o.ros2);
    imu_rows.Header(imu_prefix + "header", seq, s.time_ns, "imu1_frame", o.ros2);
    imu_rows.Number(imu_prefix + "orientation.x", q[0]);
    imu_rows.Number(imu_prefix + "orientation.y", q[1]);
    imu_rows.Number(imu_prefix + "orientation.z", q[2]);
    imu_rows.Number(imu_prefix + "orientation.w", q[3]);
    imu_rows.Vector(imu_prefix + "angular_velocity", gyro);
    imu_rows.Vector(imu_prefix + "linear_acceleration", accel);
    TableBuilder& m = lab4 ? imu_rows : mag_rows;
    m.Header(mag_prefix + "header", seq, s.time_ns, "imu1_frame", o.ros2);
    m.Vector(mag_prefix + "magnetic_field", mag_tesla * mag_scale);
    if (lab4) {
      imu_rows.Text(o.ros2 ? "raw_imu_string" : "VNYMR",
                    have_raw ? drive.imu.raw_sentences[i]
                             : VnymrOf(ypr, mag_tesla * kTeslaToGauss, accel, gyro));
    }
    // Record times last: MessageTable::size() counts them, and new columns are padded to it.
    imu.record_time_ns.push_back(s.time_ns + o.record_delay_ns);
    if (!lab4) mag.record_time_ns.push_back(s.time_ns + o.record_delay_ns);
  }
  imu_rows.MoveInto(imu);
  mag_rows.MoveInto(mag);
  out.push_back(std::move(imu));
  if (!lab4) out.push_back(std::move(mag));
}

void GpsTable(const Drive& drive, const DriveTablesOptions& o, std::vector<MessageTable>& out) {
  const bool lab4 = o.layout == DriveTableLayout::kLab4;
  MessageTable gps =
      NewTable(o.gps_topic,
               lab4 ? (o.ros2 ? kRos2GpsType : "lab4_driver/gps_msg") : "sensor_msgs/NavSatFix", o);
  if (lab4 && o.gps_sentence_column && !o.ros2) {
    MessageRegistry registry = Ros1KnownTypes();
    std::string text;
    for (const RosTypeText& type : Ros1Lab4DriverTypeTexts()) {
      if (type.name == "lab4_driver/gps_msg") text = std::string(type.text);
    }
    registry.AddDefinition("lab4_driver/gps_msg", text + "string Message\n", "drive_tables");
    gps.message_definition = registry.Ros1FullDefinition("lab4_driver/gps_msg");
  }
  TableBuilder rows;
  const bool have_raw = drive.gps.raw_sentences.size() == drive.gps.size();
  for (std::size_t i = 0; i < drive.gps.size(); ++i) {
    const GpsFix& f = drive.gps.fixes[i];
    rows.Header(lab4 && !o.ros2 ? "Header" : "header", static_cast<std::uint32_t>(i), f.time_ns,
                "GPS1_FRAME", o.ros2);
    const double tod = NanosToSeconds(((f.time_ns % kDayNs) + kDayNs) % kDayNs);
    // hhmmss.ss of the fix, as the lab's GPS drivers store UTC.
    const double hhmmss = std::floor(tod / 3600) * 10000 +
                          std::floor(std::fmod(tod, 3600) / 60) * 100 + std::fmod(tod, 60);
    if (lab4 && o.ros2) {
      rows.Number("latitude", f.latitude_deg);
      rows.Number("longitude", f.longitude_deg);
      rows.Number("altitude", Finite(f.altitude_m));
      rows.Number("hdop", Finite(f.hdop));
      rows.Number("utm_easting", f.utm_easting_m);
      rows.Number("utm_northing", f.utm_northing_m);
      char utc[32];
      std::snprintf(utc, sizeof(utc), "%09.2f", hhmmss);
      rows.Text("utc", utc);
      rows.Text("zone", std::to_string(f.utm_zone));
      rows.Text("letter", f.utm_northern ? "N" : "S");
    } else if (lab4) {
      rows.Number("Latitude", f.latitude_deg);
      rows.Number("Longitude", f.longitude_deg);
      rows.Number("HDOP", Finite(f.hdop));
      rows.Number("Altitude", Finite(f.altitude_m));
      rows.Number("UTM_easting", f.utm_easting_m);
      rows.Number("UTM_northing", f.utm_northing_m);
      rows.Number("UTC", hhmmss);
      rows.Number("Zone", f.utm_zone);
      rows.Text("Letter", f.utm_northern ? "N" : "S");
      if (o.gps_sentence_column)
        rows.Text("Message", have_raw ? drive.gps.raw_sentences[i] : GgaOf(f));
    } else {
      // NavSatStatus: -1 no fix, 0 fix, 2 GBAS (differential).
      rows.Number("status.status", f.fix_quality == 0 ? -1 : (f.fix_quality >= 2 ? 2 : 0));
      rows.Number("status.service", 1);  // SERVICE_GPS
      rows.Number("latitude", f.latitude_deg);
      rows.Number("longitude", f.longitude_deg);
      rows.Number("altitude", Finite(f.altitude_m));
      // Diagonal position covariance from HDOP with a 2.5 m CEP-like sigma per unit of HDOP.
      const double sigma2 = std::pow(2.5 * (std::isfinite(f.hdop) ? f.hdop : 1.0), 2);
      for (int k = 0; k < 9; ++k) {
        rows.Number("position_covariance[" + std::to_string(k) + "]",
                    k == 0 || k == 4 ? sigma2 : (k == 8 ? 4.0 * sigma2 : 0.0));
      }
      rows.Number("position_covariance_type", 1);  // COVARIANCE_TYPE_APPROXIMATED
    }
    gps.record_time_ns.push_back(f.time_ns + o.record_delay_ns);
  }
  rows.MoveInto(gps);
  out.push_back(std::move(gps));
}

}  // namespace

std::vector<MessageTable> DriveToTables(const Drive& drive, const DriveTablesOptions& options) {
  MagScale(options.mag_unit);  // validates the option even for a Drive without IMU
  std::vector<MessageTable> tables;
  if (!drive.imu.empty()) ImuTables(drive, options, tables);
  if (!drive.gps.empty()) GpsTable(drive, options, tables);
  return tables;
}

}  // namespace nav
