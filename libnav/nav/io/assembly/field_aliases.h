// The one alias table of the loader: which column names mean which navigation field, across the
// names real logs use (docs/loading.md lists them):
//   bagpy / rostopic CSV and decoded ROS1 bags   imu.angular_velocity.x,
//   mag_field.magnetic_field.x,
//                                                header.stamp.secs, Latitude, UTM_easting, HDOP
//   standard message types on their own topics   angular_velocity.x, magnetic_field.x, latitude
//   ROS2 (builtin_interfaces/Time)               header.stamp.sec, header.stamp.nanosec
//   plain CSVs with short names                  t, ax, gx, mx, lat, lon
// Matching ignores case and a leading "field." (the prefix `rostopic echo -p` adds).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nav/io/message_table.h"

namespace nav {

enum class NavField {
  kAccelX,
  kAccelY,
  kAccelZ,
  kGyroX,
  kGyroY,
  kGyroZ,
  kMagX,
  kMagY,
  kMagZ,
  kQuatX,
  kQuatY,
  kQuatZ,
  kQuatW,
  kYawDeg,
  kPitchDeg,
  kRollDeg,
  kLatitude,
  kLongitude,
  kAltitude,
  kHdop,
  kFixQuality,
  kNavSatStatus,
  kSatellites,
  kUtmEasting,
  kUtmNorthing,
  kUtcField,     // lab4 gps_msg "UTC": an epoch value or hhmmss, as a number or as text
  kTimeSeconds,  // a plain time column in seconds (t, time, timestamp)
  kTimeNanos,    // a time column in nanoseconds (%time of rostopic echo -p)
  kCount
};

// Stable name of a field for reports ("accel.x", "latitude", ...).
const char* NavFieldName(NavField field);

// The column names (lower case, without "field.") that mean `field`, first preferred.
const std::vector<std::string>& FieldAliases(NavField field);

// Lower-cases and strips a leading "field." / "/" so names compare as the alias table lists them.
std::string NormalizeColumnName(std::string_view name);

// Whether AssembleDrive reads a column of this name: an alias of a field, or a header stamp (a
// name holding "stamp": <prefix>.stamp.secs / .nsecs / .sec / .nanosec, or a one-column stamp).
bool IsAssemblyColumn(std::string_view name);

// Whether numeric columns of these names hold a named clock: a time column alias, a header stamp
// pair (<prefix>.secs + <prefix>.nsecs, or .sec + .nanosec) or a one-column stamp (<prefix>.stamp).
// A table without one has its clock found by content (drive_clocks.cc).
bool HasNamedClock(const std::vector<std::string_view>& numeric_names);

// The numeric columns of `table` found for each field (nullptr where absent).
struct FieldColumns {
  std::array<const Column*, static_cast<int>(NavField::kCount)> columns{};
  const Column* Get(NavField field) const { return columns[static_cast<int>(field)]; }
  bool Has(NavField field) const { return Get(field) != nullptr; }
  // True when all three of x, y, z starting at `x` are present.
  bool HasVector(NavField x) const;
};
FieldColumns FindFieldColumns(const MessageTable& table);

// The text column of `table` named as one of `field`'s aliases (nullptr when absent): a field a
// driver stores as a string (the ROS2 GPS drivers' `string utc`, "184137.00").
const Column* FindTextFieldColumn(const MessageTable& table, NavField field);

// A ROS time split in two numeric columns (prefix.secs + prefix.nsecs, or ROS2 prefix.sec +
// prefix.nanosec), or a single numeric column in seconds.
struct StampColumns {
  std::string name;  // the prefix as written in the table, e.g. "header.stamp", "Header.stamp"
  const Column* seconds = nullptr;
  const Column* nanoseconds = nullptr;  // nullptr when the stamp is one column of seconds
};

// The header stamps of a table, outer header first, then the inner ones (imu.header.stamp,
// mag_field.header.stamp, ...), in column order.
std::vector<StampColumns> FindStampColumns(const MessageTable& table);

// The text columns that hold raw sentences of the given tag ("VNYMR", "GGA"): found by content
// (the first non-empty values contain "$VNYMR" / "GGA,"), whatever the column is called.
const Column* FindSentenceColumn(const MessageTable& table, std::string_view tag);

}  // namespace nav
