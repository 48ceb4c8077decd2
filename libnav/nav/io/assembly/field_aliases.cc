#include "nav/io/assembly/field_aliases.h"

#include <algorithm>

#include "nav/core/strings.h"

namespace nav {
namespace {

struct AliasEntry {
  NavField field;
  const char* name;
  std::vector<std::string> aliases;
};

// The alias table. Order inside a row is preference: the first name present wins.
const std::vector<AliasEntry>& AliasTable() {
  static const std::vector<AliasEntry> table = {
      {NavField::kAccelX,
       "accel.x",
       {"imu.linear_acceleration.x", "linear_acceleration.x", "ax", "accel_x", "acc_x", "accel.x"}},
      {NavField::kAccelY,
       "accel.y",
       {"imu.linear_acceleration.y", "linear_acceleration.y", "ay", "accel_y", "acc_y", "accel.y"}},
      {NavField::kAccelZ,
       "accel.z",
       {"imu.linear_acceleration.z", "linear_acceleration.z", "az", "accel_z", "acc_z", "accel.z"}},
      {NavField::kGyroX,
       "gyro.x",
       {"imu.angular_velocity.x", "angular_velocity.x", "gx", "gyro_x", "gyro.x", "wx"}},
      {NavField::kGyroY,
       "gyro.y",
       {"imu.angular_velocity.y", "angular_velocity.y", "gy", "gyro_y", "gyro.y", "wy"}},
      {NavField::kGyroZ,
       "gyro.z",
       {"imu.angular_velocity.z", "angular_velocity.z", "gz", "gyro_z", "gyro.z", "wz"}},
      {NavField::kMagX,
       "mag.x",
       {"mag_field.magnetic_field.x", "magnetic_field.x", "mx", "mag_x", "mag.x"}},
      {NavField::kMagY,
       "mag.y",
       {"mag_field.magnetic_field.y", "magnetic_field.y", "my", "mag_y", "mag.y"}},
      {NavField::kMagZ,
       "mag.z",
       {"mag_field.magnetic_field.z", "magnetic_field.z", "mz", "mag_z", "mag.z"}},
      {NavField::kQuatX, "orientation.x", {"imu.orientation.x", "orientation.x", "qx"}},
      {NavField::kQuatY, "orientation.y", {"imu.orientation.y", "orientation.y", "qy"}},
      {NavField::kQuatZ, "orientation.z", {"imu.orientation.z", "orientation.z", "qz"}},
      {NavField::kQuatW, "orientation.w", {"imu.orientation.w", "orientation.w", "qw"}},
      {NavField::kYawDeg, "yaw_deg", {"yaw", "yaw_deg", "heading"}},
      {NavField::kPitchDeg, "pitch_deg", {"pitch", "pitch_deg"}},
      {NavField::kRollDeg, "roll_deg", {"roll", "roll_deg"}},
      {NavField::kLatitude, "latitude", {"latitude", "lat"}},
      {NavField::kLongitude, "longitude", {"longitude", "lon", "lng", "long"}},
      {NavField::kAltitude, "altitude", {"altitude", "alt", "height"}},
      {NavField::kHdop, "hdop", {"hdop"}},
      {NavField::kFixQuality, "fix_quality", {"fix_quality", "quality", "fix", "gps_quality"}},
      {NavField::kNavSatStatus, "status.status", {"status.status"}},
      {NavField::kSatellites,
       "satellites",
       {"satellites", "num_satellites", "num_sats", "numsats", "sats"}},
      {NavField::kUtmEasting, "utm_easting", {"utm_easting", "easting", "utm_e"}},
      {NavField::kUtmNorthing, "utm_northing", {"utm_northing", "northing", "utm_n"}},
      {NavField::kUtcField, "utc", {"utc"}},
      {NavField::kTimeSeconds, "time", {"t", "time", "timestamp", "time_s", "stamp"}},
      {NavField::kTimeNanos, "time_ns", {"%time", "time_ns", "timestamp_ns"}},
  };
  return table;
}

const AliasEntry& Entry(NavField field) {
  for (const AliasEntry& entry : AliasTable()) {
    if (entry.field == field) return entry;
  }
  return AliasTable().front();  // unreachable: every field has a row
}

}  // namespace

const char* NavFieldName(NavField field) { return Entry(field).name; }

const std::vector<std::string>& FieldAliases(NavField field) { return Entry(field).aliases; }

std::string NormalizeColumnName(std::string_view name) {
  std::string lower = ToLower(name);
  if (StartsWith(lower, "/")) lower.erase(0, 1);
  if (StartsWith(lower, "field.")) lower.erase(0, 6);
  return lower;
}

bool IsAssemblyColumn(std::string_view name) {
  const std::string normalized = NormalizeColumnName(name);
  if (normalized.find("stamp") != std::string::npos) return true;
  for (const AliasEntry& entry : AliasTable()) {
    for (const std::string& alias : entry.aliases) {
      if (normalized == alias) return true;
    }
  }
  return false;
}

bool HasNamedClock(const std::vector<std::string_view>& numeric_names) {
  std::vector<std::string> names;
  for (const std::string_view name : numeric_names) names.push_back(NormalizeColumnName(name));
  const auto has = [&names](const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  const std::pair<const char*, const char*> kSplits[] = {{".secs", ".nsecs"}, {".sec", ".nanosec"}};
  for (const std::string& name : names) {
    if (name.find("stamp") != std::string::npos) {
      if (EndsWith(name, "stamp")) return true;
      for (const auto& [secs, nsecs] : kSplits) {
        if (EndsWith(name, secs) &&
            has(name.substr(0, name.size() - std::string_view(secs).size()) + nsecs)) {
          return true;
        }
      }
    }
    for (const NavField field : {NavField::kTimeSeconds, NavField::kTimeNanos}) {
      if (std::find(Entry(field).aliases.begin(), Entry(field).aliases.end(), name) !=
          Entry(field).aliases.end()) {
        return true;
      }
    }
  }
  return false;
}

bool FieldColumns::HasVector(NavField x) const {
  const int i = static_cast<int>(x);
  return columns[i] && columns[i + 1] && columns[i + 2];
}

namespace {

// The first column of `kind` named as one of the entry's aliases (in alias order).
const Column* FindAliasColumn(const MessageTable& table, const AliasEntry& entry,
                              Column::Kind kind) {
  for (const std::string& alias : entry.aliases) {
    for (const Column& column : table.columns) {
      if (column.kind == kind && NormalizeColumnName(column.name) == alias) return &column;
    }
  }
  return nullptr;
}

}  // namespace

FieldColumns FindFieldColumns(const MessageTable& table) {
  FieldColumns found;
  for (const AliasEntry& entry : AliasTable()) {
    found.columns[static_cast<int>(entry.field)] =
        FindAliasColumn(table, entry, Column::Kind::kNumber);
  }
  return found;
}

const Column* FindTextFieldColumn(const MessageTable& table, NavField field) {
  return FindAliasColumn(table, Entry(field), Column::Kind::kText);
}

std::vector<StampColumns> FindStampColumns(const MessageTable& table) {
  // A stamp is "<prefix>.stamp" followed by secs/nsecs (ROS1) or sec/nanosec (ROS2).
  const std::pair<const char*, const char*> kSplits[] = {{".secs", ".nsecs"}, {".sec", ".nanosec"}};
  std::vector<StampColumns> stamps;
  for (const Column& column : table.columns) {
    if (column.kind != Column::Kind::kNumber) continue;
    const std::string name = NormalizeColumnName(column.name);
    for (const auto& [secs, nsecs] : kSplits) {
      if (!EndsWith(name, secs) || name.find("stamp") == std::string::npos) continue;
      const std::string prefix =
          column.name.substr(0, column.name.size() - std::string(secs).size());
      const Column* nanos = table.Find(prefix + nsecs);
      if (!nanos) {
        // Case differences between the two columns (Header.stamp.secs / header.stamp.nsecs).
        for (const Column& other : table.columns) {
          if (NormalizeColumnName(other.name) == NormalizeColumnName(prefix) + nsecs)
            nanos = &other;
        }
      }
      if (nanos && nanos->kind == Column::Kind::kNumber) {
        stamps.push_back({prefix, &column, nanos});
      }
    }
  }
  // The outer header (the shortest prefix, "header.stamp") first.
  std::stable_sort(stamps.begin(), stamps.end(), [](const StampColumns& a, const StampColumns& b) {
    return a.name.size() < b.name.size();
  });
  return stamps;
}

const Column* FindSentenceColumn(const MessageTable& table, std::string_view tag) {
  const std::string needle = tag == "GGA" ? "GGA," : "$" + std::string(tag);
  for (const Column& column : table.columns) {
    if (column.kind != Column::Kind::kText) continue;
    int looked = 0;
    for (const std::string& text : column.texts) {
      if (text.empty()) continue;
      if (text.find(needle) != std::string::npos) return &column;
      if (++looked >= 50) break;
    }
  }
  return nullptr;
}

}  // namespace nav
