#include "nav/sim/quirks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/core/units.h"
#include "nav/io/assembly/field_aliases.h"

namespace nav::sim {
namespace {

constexpr TimeNs kHourNs = 3600 * kNanosPerSecond;
constexpr TimeNs kDayNs = 86400 * kNanosPerSecond;

// The header stamp pairs of a table as the loader finds them (FindStampColumns): (seconds
// column, nanoseconds column), ROS1 or ROS2 names.
std::vector<std::pair<Column*, Column*>> StampPairs(MessageTable& table) {
  std::vector<std::pair<Column*, Column*>> pairs;
  for (const StampColumns& stamp : FindStampColumns(table)) {
    if (stamp.nanoseconds == nullptr) continue;
    pairs.emplace_back(table.Find(stamp.seconds->name), table.Find(stamp.nanoseconds->name));
  }
  return pairs;
}

// Text columns holding raw sentences, as the loader finds them (FindSentenceColumn).
std::vector<Column*> SentenceColumns(MessageTable& table) {
  std::vector<Column*> columns;
  for (const char* tag : {"VNYMR", "GGA"}) {
    const Column* found = FindSentenceColumn(table, tag);
    Column* column = found ? table.Find(found->name) : nullptr;
    if (column && std::find(columns.begin(), columns.end(), column) == columns.end()) {
      columns.push_back(column);
    }
  }
  return columns;
}

bool IsImuTable(const MessageTable& table) {
  for (const Column& column : table.columns) {
    if (column.name.find("angular_velocity") != std::string::npos ||
        column.name.find("magnetic_field") != std::string::npos) {
      return true;
    }
  }
  return false;
}

std::string WithoutLineEnd(std::string sentence) {
  while (!sentence.empty() && (sentence.back() == '\r' || sentence.back() == '\n')) {
    sentence.pop_back();
  }
  return sentence;
}

void ForEachSentence(MessageTable& table, std::string (*change)(std::string)) {
  for (Column* column : SentenceColumns(table)) {
    for (std::string& text : column->texts) text = change(std::move(text));
  }
}

// "b'$VNYMR,...*6B\r\n'" with the backslashes written out, as str(bytes) gives in Python.
std::string BytesRepr(std::string sentence) {
  return "b'" + WithoutLineEnd(std::move(sentence)) + "\\r\\n'";
}

std::string NoChecksum(std::string sentence) {
  sentence = WithoutLineEnd(std::move(sentence));
  const std::size_t star = sentence.rfind('*');
  if (star != std::string::npos) sentence.resize(star);
  return sentence;
}

// Record times of a driver that flushed every 43 ms: each message gets the end of its 43 ms
// bucket, plus 1 us per message already in the bucket (strictly increasing, as a bag stores it).
void BunchRecordTimes(MessageTable& table) {
  constexpr TimeNs kBucketNs = 43'000'000;
  TimeNs last = 0;
  for (TimeNs& t : table.record_time_ns) {
    const TimeNs bucket_end = (t / kBucketNs + 1) * kBucketNs;
    t = std::max(bucket_end, last + 1000);
    last = t;
  }
}

// The GPS UTC field as Unix seconds one day early (ampomah-i's GPS `UTC`).
void UtcDayOff(MessageTable& table) {
  for (Column& column : table.columns) {
    if (column.name != "UTC" && column.name != "utc") continue;
    for (std::size_t i = 0; i < table.record_time_ns.size() && i < column.size(); ++i) {
      const double unix_s = NanosToSeconds(table.record_time_ns[i] - kDayNs);
      if (column.kind == Column::Kind::kNumber) {
        column.numbers[i] = unix_s;
      } else {
        char text[32];
        std::snprintf(text, sizeof(text), "%.2f", unix_s);
        column.texts[i] = text;
      }
    }
  }
}

// Covariance columns a careless export filled with Python object reprs and unquoted tuples.
void GarbageCovariances(MessageTable& table) {
  if (!IsImuTable(table)) return;
  const std::size_t rows = table.size();
  table.GetOrAdd("imu.orientation_covariance", Column::Kind::kText);
  table.GetOrAdd("imu.angular_velocity_covariance", Column::Kind::kText);
  // Found after both are added: adding a column may move the others.
  Column& memory = *table.Find("imu.orientation_covariance");
  Column& tuple = *table.Find("imu.angular_velocity_covariance");
  for (std::size_t i = 0; i < rows; ++i) {
    char text[48];
    std::snprintf(text, sizeof(text), "<memory at 0x7f3a%08zx>", 0x5c2e1d80 + 16 * i);
    memory.texts[i] = text;
    tuple.texts[i] = "(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)";
  }
}

// bagpy's covariance fields: a float64[9] per message part, written as a quoted Python tuple
// "(0.0, 0.0, ...)" right after the part's last field (ampomah-i's imu.csv), 9 zeros as the lab
// drivers leave them.
void CovarianceTuples(MessageTable& table) {
  if (!IsImuTable(table)) return;
  static const char* const kAfter[][2] = {
      {"imu.orientation.w", "imu.orientation_covariance"},
      {"imu.angular_velocity.z", "imu.angular_velocity_covariance"},
      {"imu.linear_acceleration.z", "imu.linear_acceleration_covariance"},
      {"mag_field.magnetic_field.z", "mag_field.magnetic_field_covariance"},
  };
  for (const auto& [after, name] : kAfter) {
    const auto at = std::find_if(table.columns.begin(), table.columns.end(),
                                 [&](const Column& c) { return c.name == after; });
    if (at == table.columns.end() || table.Find(name) != nullptr) continue;
    Column tuple;
    tuple.name = name;
    tuple.kind = Column::Kind::kText;
    tuple.texts.assign(table.size(), "(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)");
    table.columns.insert(at + 1, std::move(tuple));
  }
}

void ApplyToTable(const std::string& quirk, MessageTable& table) {
  if (quirk == "stamp-midnight" || quirk == "stamp-zero" || quirk == "stamp-nsecs-seconds") {
    for (auto [secs, nsecs] : StampPairs(table)) {
      for (std::size_t i = 0; i < secs->numbers.size(); ++i) {
        double& s = secs->numbers[i];
        double& n = nsecs->numbers[i];
        if (quirk == "stamp-midnight") s = std::fmod(s, 86400.0);  // time of day, date lost
        if (quirk == "stamp-zero") s = n = 0.0;
        if (quirk == "stamp-nsecs-seconds") n = s;  // the seconds written into nsecs too
      }
    }
  } else if (quirk == "record-bunched") {
    if (IsImuTable(table)) BunchRecordTimes(table);
  } else if (quirk == "utc-day-off") {
    UtcDayOff(table);
  } else if (quirk == "bytes-repr") {
    ForEachSentence(table, BytesRepr);
  } else if (quirk == "no-checksum") {
    ForEachSentence(table, NoChecksum);
  } else if (quirk == "gyro-rad-twice") {
    for (Column& column : table.columns) {
      if (column.name.find("angular_velocity.") == std::string::npos) continue;
      for (double& v : column.numbers) v *= kDegToRad;  // rad/s "converted" once more
    }
  } else if (quirk == "topic-no-slash") {
    if (!table.topic.empty() && table.topic.front() == '/') table.topic.erase(0, 1);
  } else if (quirk == "csv-headerless-spill") {
    ForEachSentence(table, WithoutLineEnd);  // an unquoted CR/LF would end the row
    GarbageCovariances(table);
  } else if (quirk == "csv-covariance-tuples") {
    CovarianceTuples(table);
  }
}

// Every sample at or after `from` an hour later.
template <typename T>
void ShiftFrom(std::vector<T>& items, TimeNs from) {
  for (T& item : items) {
    if (item.time_ns >= from) item.time_ns += kHourNs;
  }
}

// Where a second recording starts: the middle of the stop nearest `middle` (each recording then
// starts and ends parked, as a student's does), else `middle` itself.
TimeNs SplitTime(const Truth& truth, TimeNs middle) {
  TimeNs best = middle, best_distance = -1;
  const std::vector<TruthSample>& s = truth.samples;
  for (std::size_t i = 1; i < s.size(); ++i) {
    if (s[i].speed_mps != 0.0 || s[i - 1].speed_mps == 0.0) continue;  // a stop starts at i
    std::size_t j = i;
    while (j + 1 < s.size() && s[j + 1].speed_mps == 0.0) ++j;
    if (j + 1 >= s.size()) break;  // parked to the end
    const TimeNs centre = s[i].time_ns + (s[j].time_ns - s[i].time_ns) / 2;
    const TimeNs distance = centre > middle ? centre - middle : middle - centre;
    if (best_distance < 0 || distance < best_distance) {
      best = centre;
      best_distance = distance;
    }
  }
  return best;
}

}  // namespace

const std::vector<QuirkInfo>& Quirks() {
  static const std::vector<QuirkInfo> quirks = {
      {"mag-tesla", "magnetometer fields in tesla (the default writes gauss, as the lab drivers)",
       false},
      {"bytes-repr", "raw sentences stored as Python bytes reprs b'$VNYMR,...*6B\\r\\n'", false},
      {"no-checksum", "raw sentences without the *hh checksum", false},
      {"stamp-midnight", "header stamps in seconds since UTC midnight (record time right)", false},
      {"stamp-zero", "header stamps all zero (record time right)", false},
      {"stamp-nsecs-seconds", "header nsecs holding the seconds (record time right)", false},
      {"record-bunched", "IMU record times bunched at 43 ms, header stamps a clean 25 ms", false},
      {"utc-day-off", "GPS UTC field as Unix time one day early", false},
      {"split-files", "IMU and GPS recorded into separate files", false},
      {"topic-no-slash", "topic names without the leading '/'", false},
      {"hour-gap", "two recordings an hour apart in one file", false},
      {"imu-1hz", "an IMU that ran at 1 Hz", false},
      {"gps-sparse", "GPS at 0.78 Hz with 2.6-3.8 s gaps", false},
      {"gyro-rad-twice", "gyro fields converted to rad/s twice (pi/180 too small)", false},
      {"mount-backward", "the IMU mounted with x pointing backward", false},
      {"csv-headerless-spill",
       "headerless CSV, raw sentences unquoted over several fields, garbage covariance columns",
       true},
      {"csv-crlf", "CSV with CR/LF line ends and CR/LF inside quoted sentences", true},
      {"csv-covariance-tuples",
       "IMU covariances as quoted tuples \"(0.0, ...)\" after each part's fields, as bagpy writes",
       true},
  };
  return quirks;
}

bool HasQuirk(const std::vector<std::string>& quirks, const std::string& name) {
  return std::find(quirks.begin(), quirks.end(), name) != quirks.end();
}

void CheckQuirks(const std::vector<std::string>& quirks, const std::string& format) {
  for (const std::string& name : quirks) {
    const QuirkInfo* found = nullptr;
    std::string known;
    for (const QuirkInfo& q : Quirks()) {
      if (q.name == name) found = &q;
      AppendToList(known, q.name);
    }
    if (!found) throw Error("unknown quirk '" + name + "': expected one of " + known);
    if (found->csv_only && format != "csv") {
      throw Error("quirk '" + name + "' needs --format csv, got '" + format + "'");
    }
  }
}

SimulatedDrive SimulateWithQuirks(SimulationConfig config, const Route& route,
                                  const std::vector<std::string>& quirks) {
  if (HasQuirk(quirks, "imu-1hz")) config.imu.rate_hz = 1.0;
  if (HasQuirk(quirks, "gps-sparse")) {
    config.gps.rate_hz = 0.78;
    config.gps.dropout_probability = 0.25;
  }
  if (HasQuirk(quirks, "mount-backward")) config.imu.mount_yaw_rad += kPi;
  SimulatedDrive sim = Simulate(config, route);
  if (HasQuirk(quirks, "hour-gap") && !sim.drive.imu.empty()) {
    Drive& d = sim.drive;
    const TimeNs first = d.imu.samples.front().time_ns, last = d.imu.samples.back().time_ns;
    const TimeNs split = SplitTime(sim.truth, first + (last - first) / 2);
    ShiftFrom(d.imu.samples, split);
    ShiftFrom(d.gps.fixes, split);
    ShiftFrom(sim.truth.samples, split);
    ShiftFrom(sim.truth.gps, split);
    d.gps.raw_sentences.clear();  // their GGA times of day: formatted again from the fixes
    TimeNs before = first;
    for (const ImuSample& s : d.imu.samples) {
      if (s.time_ns < split) before = s.time_ns;
    }
    d.metadata.segments = {{first, before}, {split + kHourNs, last + kHourNs}};
  }
  return sim;
}

void ApplyTableQuirks(const std::vector<std::string>& quirks, std::vector<MessageTable>& tables) {
  for (const std::string& quirk : quirks) {
    for (MessageTable& table : tables) ApplyToTable(quirk, table);
  }
}

}  // namespace nav::sim
