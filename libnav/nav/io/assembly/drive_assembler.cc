// AssembleDrive: tables -> Drive. The steps, each a function here or in the files of
// drive_parts.h:
//   1. classify tables (IMU, separate magnetometer, GPS) by their columns or sentences;
//   2. per table, gather its rows in the log's units and the sensor frame, its clock candidates
//      (drive_clocks.cc) and its raw sentences (parsed with nav/io/text/nmea.h, filling rows that
//      only have a sentence; drive_imu.cc, drive_gps.cc);
//   3. cross-check decoded fields with the sentences, decide units, choose the clock;
//   4. convert to SI and the vehicle frame, filter the timeline, merge tables by time;
//   5. gaps, rate, segments, and every decision into drive.metadata.
#include "nav/io/assembly/drive_assembler.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "nav/io/assembly/drive_parts.h"

namespace nav {
namespace assembly {
namespace {

// ---------------------------------------------------------------------------------------------
// Selection of tables.

bool TopicMatches(const MessageTable& table, const std::string& wanted) {
  return StripSlash(table.topic) == StripSlash(wanted) || table.source_file == wanted;
}

std::string ListTopics(const LogContents& contents) {
  std::string list;
  for (const MessageTable& table : contents.tables) {
    AppendToList(list, TableNameAndType(table) + (table.size() == 0 ? " (no messages)" : ""));
  }
  return list.empty() ? "none" : list;
}

// What the readers said about a damaged container (truncated, corrupt chunks, skipped records):
// appended to "no stream" errors, which would otherwise hide why the streams are missing.
std::string ReaderRemarks(const LogContents& contents) {
  std::string remarks;
  for (const Warning& warning : contents.warnings) {
    AppendToList(remarks, warning.code + ": " + warning.message, "; ");
  }
  for (const auto& [kind, n] : contents.skipped.counts()) {
    AppendToList(remarks, Count(n) + " skipped: " + kind, "; ");
  }
  return remarks.empty() ? "" : " (the reader reported: " + remarks + ")";
}

// Tables of a stream's type without a single message (a topic recorded but never published, or
// whose messages a damaged file lost) are no stream: they are named, not chosen.
std::vector<const MessageTable*> WithoutEmptyTables(
    const std::vector<const MessageTable*>& candidates, const std::string& stream,
    DriveMetadata& metadata) {
  std::vector<const MessageTable*> kept;
  std::string empty;
  for (const MessageTable* table : candidates) {
    if (table->size() > 0) {
      kept.push_back(table);
    } else {
      AppendToList(empty, TableNameAndType(*table));
    }
  }
  if (!empty.empty()) {
    metadata.Warn(stream + "-topic-empty", stream + " topics without messages, not used: " + empty);
  }
  return kept;
}

// The tables of one stream: the topic requested, else every table of the most frequent topic
// (split files of one recording share it); others are named in a warning.
std::vector<const MessageTable*> SelectTables(const LogContents& contents,
                                              const std::vector<const MessageTable*>& candidates,
                                              const std::string& wanted, const std::string& stream,
                                              DriveMetadata& metadata) {
  std::vector<const MessageTable*> chosen;
  if (!wanted.empty()) {
    bool matched = false;
    std::string empty;  // matching topics without messages
    for (const MessageTable& table : contents.tables) {
      if (!TopicMatches(table, wanted)) continue;
      matched = true;
      if (table.size() == 0) AppendToList(empty, TableNameAndType(table));
      if (std::find(candidates.begin(), candidates.end(), &table) != candidates.end()) {
        chosen.push_back(&table);
      }
    }
    if (matched && chosen.empty() && !empty.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' holds no messages (an empty topic: " +
                  empty + "); the log holds: " + ListTopics(contents));
    }
    if (matched && chosen.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' holds no " + stream +
                  " data (no matching columns or sentences, see docs/loading.md); the log holds: " +
                  ListTopics(contents));
    }
    if (chosen.empty()) {
      throw Error("--" + stream + "-topic '" + wanted + "' is not in " +
                  (contents.files.empty() ? std::string("the log") : contents.files.front()) +
                  "; it holds: " + ListTopics(contents));
    }
    return chosen;
  }
  std::map<std::string, std::size_t> rows_by_topic;
  for (const MessageTable* table : candidates) rows_by_topic[TableName(*table)] += table->size();
  std::string best;
  std::size_t best_rows = 0;
  for (const auto& [topic, rows] : rows_by_topic) {
    if (rows > best_rows || best.empty()) {
      best = topic;
      best_rows = rows;
    }
  }
  std::string ignored;
  for (const MessageTable* table : candidates) {
    if (TableName(*table) == best) {
      chosen.push_back(table);
    } else {
      AppendToList(ignored, TableName(*table));
    }
  }
  if (!ignored.empty()) {
    metadata.Warn(stream + "-several-topics", "several " + stream + " streams: using " + best +
                                                  ", ignoring " + ignored + " (choose with --" +
                                                  stream + "-topic)");
  }
  return chosen;
}

// ---------------------------------------------------------------------------------------------
// Stream summaries.

// The count, median rate, duration and gaps of a stream's sample times.
void FillStreamTiming(const std::vector<TimeNs>& times, const LoadOptions& options,
                      StreamInfo& info) {
  info.count = times.size();
  info.rate_hz = MedianRateHz(times);
  info.duration_s = times.size() > 1 ? NanosToSeconds(times.back() - times.front()) : 0.0;
  info.gaps = FindGaps(times, options.gap_factor);
}

void FillStreamInfo(const std::vector<const MessageTable*>& tables,
                    const std::vector<TimeNs>& times, const ClockChoice& clock,
                    const LoadOptions& options, StreamInfo& info) {
  for (const MessageTable* table : tables) {
    if (std::find(info.source_files.begin(), info.source_files.end(), table->source_file) ==
        info.source_files.end()) {
      info.source_files.push_back(table->source_file);
    }
  }
  info.topic = TableName(*tables.front());
  info.message_type = tables.front()->message_type;
  info.clock = clock.name;
  info.clock_reason = clock.reason;
  FillStreamTiming(times, options, info);
}

// Merges parts of several tables by time; a time already present is a cross-file duplicate.
template <typename Item>
void SortByTime(std::vector<Item>& items, std::vector<std::string>& raw, TimeNs Item::*time,
                SkipCounts& skipped, const std::string& stream) {
  std::vector<std::size_t> order(items.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return items[a].*time < items[b].*time; });
  std::vector<Item> sorted;
  std::vector<std::string> sorted_raw;
  for (std::size_t k : order) {
    if (!sorted.empty() && sorted.back().*time == items[k].*time) {
      skipped.Add(stream + ": duplicate time stamp across files");
      continue;
    }
    sorted.push_back(items[k]);
    if (!raw.empty()) sorted_raw.push_back(std::move(raw[k]));  // each k once: a permutation
  }
  items = std::move(sorted);
  raw = std::move(sorted_raw);
}

void WarnUnit(const UnitDecision& unit, const std::string& what, DriveMetadata& metadata) {
  if (!unit.warning.empty()) metadata.Warn(unit.warning, what + ": " + unit.reason);
}

// At rest the vehicle-frame accelerometer reads +g on z; a median near -g means the data is
// already in the vehicle frame or the mounting is wrong.
void CheckGravity(const ImuSeries& imu, DriveMetadata& metadata) {
  std::vector<double> z, norm;
  for (const ImuSample& s : imu.samples) {
    z.push_back(s.accel_mps2.z());
    norm.push_back(s.accel_mps2.norm());
  }
  if (z.empty()) return;
  const double median_z = Median(z), median_norm = Median(norm);
  if (median_norm < 0.5 * kStandardGravityMps2 || median_norm > 1.5 * kStandardGravityMps2) {
    metadata.Warn("accel-unit-suspect", Format("median |accel| = %.3g, not about 9.8 m/s^2: the "
                                               "accelerometer may not be in m/s^2",
                                               median_norm));
  } else if (median_z < -0.5 * kStandardGravityMps2) {
    metadata.Warn("imu-frame-suspect",
                  Format("vehicle-frame accel z has median %.2f m/s^2 (should be about +9.8 with "
                         "z up): the data may already be in the vehicle frame (--mounting "
                         "vehicle) or the sensor is mounted upside down",
                         median_z));
  }
}

// "file:topic" (or the file alone for CSVs and text logs): how warnings name a table.
std::string TableLabel(const MessageTable& table) {
  return table.source_file +
         (table.topic.empty() || table.topic == table.source_file ? "" : ":" + table.topic);
}

// ramirez-adr: the VN-100 ran at 1 Hz. Later stages integrate the gyro, so say so loudly.
void WarnLowImuRate(const StreamInfo& imu, const LoadOptions& options, DriveMetadata& metadata) {
  if (imu.count > 1 && imu.rate_hz < options.min_imu_rate_hz) {
    metadata.Warn("imu-low-rate",
                  Format("IMU LOW RATE: the IMU runs at %.2f Hz, below %.0f Hz: gyro integration "
                         "and dead reckoning will be poor (the VN-100 normally runs at 40 Hz)",
                         imu.rate_hz, options.min_imu_rate_hz));
  }
}

void WarnGaps(const std::string& stream, const StreamInfo& info, const LoadOptions& options,
              DriveMetadata& metadata) {
  if (info.gaps.empty()) return;
  double longest = 0.0;
  for (const Gap& gap : info.gaps) longest = std::max(longest, gap.duration_s());
  metadata.Warn(stream + "-gaps", Count(info.gaps.size()) + " " + stream + " gaps longer than " +
                                      Format("%.0f", options.gap_factor) +
                                      " median periods (longest " + Format("%.1f", longest) +
                                      " s)");
}

void AssembleImu(const std::vector<const MessageTable*>& imu_tables,
                 const std::vector<const MessageTable*>& mag_tables, const LoadOptions& options,
                 Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  ClockChoice first_clock;
  for (const MessageTable* table : imu_tables) {
    const std::string what = TableLabel(*table);
    WarnIncompleteVectors(*table, what, metadata);
    ImuRows rows = GatherImuRows(*table);
    ImuPart part = BuildImuPart(rows, options, what, metadata);
    if (table == imu_tables.front()) {
      first_clock = part.clock;
      metadata.mag_unit_detected = rows.has_mag || rows.has_sentence ? part.mag_unit.unit : "";
      metadata.gyro_unit_detected = part.gyro_unit.unit;
    }
    WarnUnit(part.mag_unit, what, metadata);
    WarnUnit(part.gyro_unit, what, metadata);
    if (drive.imu.samples.empty() && drive.imu.raw_sentences.empty()) {
      drive.imu.samples = std::move(part.samples);
      drive.imu.raw_sentences = std::move(part.raw);
    } else {
      drive.imu.samples.insert(drive.imu.samples.end(), part.samples.begin(), part.samples.end());
      drive.imu.raw_sentences.insert(drive.imu.raw_sentences.end(),
                                     std::make_move_iterator(part.raw.begin()),
                                     std::make_move_iterator(part.raw.end()));
    }
  }
  if (drive.imu.raw_sentences.size() != drive.imu.samples.size()) drive.imu.raw_sentences.clear();
  if (imu_tables.size() > 1) {
    SortByTime(drive.imu.samples, drive.imu.raw_sentences, &ImuSample::time_ns, metadata.skipped,
               "imu");
  }
  for (const MessageTable* table : mag_tables) {
    MergeMagByTime(BuildMagPart(*table, options, TableLabel(*table), metadata), drive.imu,
                   metadata);
    if (metadata.mag_unit_detected.empty()) metadata.mag_unit_detected = "tesla";
  }
  std::vector<TimeNs> times;
  for (const ImuSample& s : drive.imu.samples) times.push_back(s.time_ns);
  FillStreamInfo(imu_tables, times, first_clock, options, metadata.imu);
  CheckGravity(drive.imu, metadata);
  WarnLowImuRate(metadata.imu, options, metadata);
  WarnGaps("imu", metadata.imu, options, metadata);
}

void AssembleGps(const std::vector<const MessageTable*>& gps_tables, const LoadOptions& options,
                 Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  ClockChoice first_clock;
  for (const MessageTable* table : gps_tables) {
    GpsPart part = BuildGpsPart(*table, options, TableLabel(*table), metadata);
    if (table == gps_tables.front()) first_clock = part.clock;
    drive.gps.fixes.insert(drive.gps.fixes.end(), part.fixes.begin(), part.fixes.end());
    drive.gps.raw_sentences.insert(drive.gps.raw_sentences.end(), part.raw.begin(), part.raw.end());
  }
  if (drive.gps.raw_sentences.size() != drive.gps.fixes.size()) drive.gps.raw_sentences.clear();
  if (gps_tables.size() > 1) {
    SortByTime(drive.gps.fixes, drive.gps.raw_sentences, &GpsFix::time_ns, metadata.skipped, "gps");
  }
  std::vector<TimeNs> times;
  for (const GpsFix& f : drive.gps.fixes) times.push_back(f.time_ns);
  FillStreamInfo(gps_tables, times, first_clock, options, metadata.gps);
  ReportRepeatedFixes(drive.gps, metadata);
  WarnGaps("gps", metadata.gps, options, metadata);
}

void ReportSegments(const Drive& drive, const LoadOptions& options, DriveMetadata& metadata) {
  std::vector<TimeNs> times;
  for (const ImuSample& s : drive.imu.samples) times.push_back(s.time_ns);
  for (const GpsFix& f : drive.gps.fixes) times.push_back(f.time_ns);
  metadata.segments = SplitSegments(times, options.segment_gap_s);
  if (metadata.segments.size() > 1) {
    std::string list;
    for (std::size_t i = 0; i < metadata.segments.size(); ++i) {
      const RecordingSegment& s = metadata.segments[i];
      list += (i ? "; " : "") + Format("%.1f s", NanosToSeconds(s.end_ns - s.start_ns));
      if (i > 0) {
        list += Format(" after a %.0f s pause",
                       NanosToSeconds(s.start_ns - metadata.segments[i - 1].end_ns));
      }
    }
    metadata.Warn(
        "recording-segments",
        Count(metadata.segments.size()) + " recordings in one log, split at pauses longer than " +
            Format("%.0f", options.segment_gap_s) + " s: " + list +
            (options.segment == 0
                 ? "; the estimators treat the log as one recording across the pauses: "
                   "use --segment N (or --calibration-segment / --drive-segment N) to analyse one"
                 : ""));
  }
}

// Keeps the items (and their parallel raw sentences) inside [start, end].
template <typename Item>
void KeepWithin(std::vector<Item>& items, std::vector<std::string>& raw, TimeNs start, TimeNs end) {
  std::vector<Item> kept;
  std::vector<std::string> kept_raw;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].time_ns < start || items[i].time_ns > end) continue;
    kept.push_back(items[i]);
    if (i < raw.size()) kept_raw.push_back(std::move(raw[i]));
  }
  items = std::move(kept);
  raw = std::move(kept_raw);
}

// The stream summary of the samples left.
template <typename Item>
void RefreshStreamInfo(const std::vector<Item>& items, const LoadOptions& options,
                       StreamInfo& info) {
  std::vector<TimeNs> times;
  for (const Item& item : items) times.push_back(item.time_ns);
  FillStreamTiming(times, options, info);
}

// --segment N: only the N-th recording of the log is kept; what is left out is reported.
void SelectSegment(const LoadOptions& options, Drive& drive) {
  DriveMetadata& metadata = drive.metadata;
  if (options.segment == 0) return;
  const std::string file = metadata.source_files.empty() ? "log" : metadata.source_files.front();
  if (options.segment < 0 || static_cast<std::size_t>(options.segment) > metadata.segments.size()) {
    throw Error(file + ": recording segment " + std::to_string(options.segment) +
                " (--segment, --calibration-segment or --drive-segment): expected 0 (the whole "
                "log) or 1.." +
                std::to_string(metadata.segments.size()) + ", the log's recording segments");
  }
  const RecordingSegment segment = metadata.segments[static_cast<std::size_t>(options.segment - 1)];
  const std::size_t imu_before = drive.imu.size(), gps_before = drive.gps.size();
  KeepWithin(drive.imu.samples, drive.imu.raw_sentences, segment.start_ns, segment.end_ns);
  KeepWithin(drive.gps.fixes, drive.gps.raw_sentences, segment.start_ns, segment.end_ns);
  if (imu_before > 0) RefreshStreamInfo(drive.imu.samples, options, metadata.imu);
  if (gps_before > 0) RefreshStreamInfo(drive.gps.fixes, options, metadata.gps);
  metadata.Warn("segment-selected", "recording segment " + std::to_string(options.segment) +
                                        " of " + Count(metadata.segments.size()) +
                                        Format(" used (%.1f s); left out: ",
                                               NanosToSeconds(segment.end_ns - segment.start_ns)) +
                                        Count(imu_before - drive.imu.size()) + " IMU samples, " +
                                        Count(gps_before - drive.gps.size()) + " GPS fixes");
  metadata.segments = {segment};
}

void CheckOverlap(const Drive& drive, DriveMetadata& metadata) {
  if (drive.imu.empty() || drive.gps.empty()) return;
  const TimeNs imu0 = drive.imu.samples.front().time_ns, imu1 = drive.imu.samples.back().time_ns;
  const TimeNs gps0 = drive.gps.fixes.front().time_ns, gps1 = drive.gps.fixes.back().time_ns;
  if (gps1 < imu0 || gps0 > imu1) {
    metadata.Warn(
        "streams-do-not-overlap",
        Format("the IMU (%.0f..%.0f s) and ", NanosToSeconds(imu0), NanosToSeconds(imu1)) +
            Format("GPS (%.0f..%.0f s) time ranges do not overlap: the clocks disagree "
                   "(see --imu-clock / --gps-clock)",
                   NanosToSeconds(gps0), NanosToSeconds(gps1)));
  }
}

// When nothing else could check the gyro scale (no $VNYMR, no onboard attitude), compare it with
// the turning the accelerometer and GPS speed show.
void CheckGyroAgainstTurning(const Drive& drive, const LoadOptions& options,
                             DriveMetadata& metadata) {
  if (options.gyro_unit != "auto" || drive.imu.empty() || drive.gps.empty()) return;
  if (!drive.imu.raw_sentences.empty()) return;
  for (const ImuSample& s : drive.imu.samples) {
    if (s.has_onboard()) return;
  }
  const UnitDecision decision = GyroUnitFromTurning(drive.imu, drive.gps);
  if (!decision.warning.empty()) metadata.Warn(decision.warning, decision.reason);
}

// A sensor mounted the other way round than --mounting says: accel x against the GPS speed
// changes (MountingFromSpeedChanges); warned, not changed.
void CheckMountingAgainstGps(const Drive& drive, DriveMetadata& metadata) {
  if (drive.imu.empty() || drive.gps.empty()) return;
  const UnitDecision decision = MountingFromSpeedChanges(drive.imu, drive.gps);
  if (!decision.warning.empty()) metadata.Warn(decision.warning, decision.reason);
}

// Tables that hold no stream (e.g. /rosout) are named, not silently dropped.
void ReportIgnoredTables(const LogContents& contents,
                         const std::vector<std::vector<const MessageTable*>>& used,
                         DriveMetadata& metadata) {
  std::string ignored;
  for (const MessageTable& table : contents.tables) {
    bool is_used = false;
    for (const auto& list : used) {
      is_used = is_used || std::find(list.begin(), list.end(), &table) != list.end();
    }
    if (!is_used) {
      AppendToList(ignored, TableNameAndType(table));
    }
  }
  if (!ignored.empty()) {
    metadata.Warn("table-ignored",
                  "tables without IMU, magnetometer or GPS data, not used: " + ignored);
  }
}

// Sentence-only tables (NMEA text logs, headerless CSVs): rows whose sentence is neither $VNYMR nor
// GGA belong to no stream; they are counted.
void CountForeignSentenceRows(const LogContents& contents, DriveMetadata& metadata) {
  for (const MessageTable& table : contents.tables) {
    const FieldColumns fields = FindFieldColumns(table);
    if (fields.HasVector(NavField::kAccelX) || fields.HasVector(NavField::kGyroX) ||
        fields.Has(NavField::kLatitude)) {
      continue;
    }
    const Column* imu = FindSentenceColumn(table, "VNYMR");
    const Column* gps = FindSentenceColumn(table, "GGA");
    const Column* column = imu ? imu : gps;
    if (!column || (imu && gps && imu != gps)) continue;
    std::size_t foreign = 0;
    for (const std::string& text : column->texts) {
      foreign += text.find("VNYMR") == std::string::npos && text.find("GGA,") == std::string::npos;
    }
    if (foreign > 0) metadata.skipped.Add("row without a $VNYMR or GGA sentence", foreign);
  }
}

}  // namespace
}  // namespace assembly

StreamKinds FindStreamKinds(const LogContents& contents) {
  using namespace assembly;  // NOLINT: the table classification of drive_parts.h
  StreamKinds kinds;
  for (const MessageTable& table : contents.tables) {
    const FieldColumns fields = FindFieldColumns(table);
    kinds.imu = kinds.imu || IsImuTable(table, fields);
    kinds.mag = kinds.mag || IsMagOnlyTable(table, fields);
    kinds.gps = kinds.gps || IsGpsTable(table, fields);
  }
  return kinds;
}

Drive AssembleDrive(const LogContents& contents, const LoadOptions& options) {
  using namespace assembly;  // NOLINT: the steps of drive_parts.h and this file
  Drive drive;
  DriveMetadata& metadata = drive.metadata;
  metadata.source_files = contents.files;
  metadata.format = contents.format;
  metadata.mounting = options.mounting;
  metadata.warnings = contents.warnings;
  metadata.skipped.Merge(contents.skipped);

  std::vector<const MessageTable*> imu_candidates, mag_candidates, gps_candidates;
  for (const MessageTable& table : contents.tables) {
    const FieldColumns fields = FindFieldColumns(table);
    if (IsImuTable(table, fields)) imu_candidates.push_back(&table);
    if (IsMagOnlyTable(table, fields)) mag_candidates.push_back(&table);
    if (IsGpsTable(table, fields)) gps_candidates.push_back(&table);
  }
  // Empty topics of a stream's type are warned about here, not again as tables without data.
  ReportIgnoredTables(contents, {imu_candidates, mag_candidates, gps_candidates}, metadata);
  imu_candidates = WithoutEmptyTables(imu_candidates, "imu", metadata);
  mag_candidates = WithoutEmptyTables(mag_candidates, "mag", metadata);
  gps_candidates = WithoutEmptyTables(gps_candidates, "gps", metadata);
  const std::vector<const MessageTable*> imu_tables =
      imu_candidates.empty() && options.imu_topic.empty()
          ? imu_candidates
          : SelectTables(contents, imu_candidates, options.imu_topic, "imu", metadata);
  const std::vector<const MessageTable*> gps_tables =
      gps_candidates.empty() && options.gps_topic.empty()
          ? gps_candidates
          : SelectTables(contents, gps_candidates, options.gps_topic, "gps", metadata);
  if (imu_tables.empty() && gps_tables.empty()) {
    throw Error((contents.files.empty() ? std::string("log") : contents.files.front()) +
                ": no IMU or GPS stream found (expected accelerometer/gyro columns, $VNYMR "
                "sentences, latitude/longitude columns or GGA sentences); it holds: " +
                ListTopics(contents) + ReaderRemarks(contents));
  }
  CountForeignSentenceRows(contents, metadata);
  if (!imu_tables.empty()) AssembleImu(imu_tables, mag_candidates, options, drive);
  if (imu_tables.empty()) metadata.Warn("no-imu", "the log has no IMU stream");
  if (!gps_tables.empty()) AssembleGps(gps_tables, options, drive);
  if (gps_tables.empty()) metadata.Warn("no-gps", "the log has no GPS stream");
  CheckGyroAgainstTurning(drive, options, metadata);
  CheckMountingAgainstGps(drive, metadata);
  ReportSegments(drive, options, metadata);
  SelectSegment(options, drive);
  CheckOverlap(drive, metadata);
  if (metadata.skipped.Total() > 0) {
    std::string list;
    for (const auto& [kind, n] : metadata.skipped.counts()) {
      AppendToList(list, Count(n) + " " + kind);
    }
    metadata.Warn("records-skipped", "skipped records: " + list);
  }
  return drive;
}

}  // namespace nav
