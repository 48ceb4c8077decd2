// AssembleDrive, steps 2-4 for IMU and magnetometer tables: rows, units, cross-checks,
// onboard attitude, samples in SI and the vehicle frame (drive_parts.h).
#include "nav/io/assembly/drive_parts.h"

namespace nav::assembly {

// ---------------------------------------------------------------------------------------------
// IMU rows of one table, in the log's units and the sensor frame.

// Says what the loader did with sentences in an unusual form (codes <stream>-sentence-no-checksum,
// <stream>-sentence-bytes-repr).
void ReportSentenceForms(const SentenceForms& forms, const std::string& stream,
                         const std::string& sentence, const std::string& what,
                         DriveMetadata& metadata) {
  if (forms.without_checksum > 0) {
    metadata.Warn(stream + "-sentence-no-checksum",
                  what + ": " + std::to_string(forms.without_checksum) + " of " +
                      std::to_string(forms.parsed) + " " + sentence +
                      " sentences have no *hh checksum: parsed without verification");
  }
  if (forms.bytes_repr > 0) {
    metadata.Warn(stream + "-sentence-bytes-repr",
                  what + ": " + std::to_string(forms.bytes_repr) + " of " +
                      std::to_string(forms.parsed) + " " + sentence +
                      " sentences are Python bytes reprs (b'...\\r\\n'): unwrapped and parsed");
  }
}

bool IsImuTable(const MessageTable& table, const FieldColumns& fields) {
  return fields.HasVector(NavField::kAccelX) || fields.HasVector(NavField::kGyroX) ||
         FindSentenceColumn(table, "VNYMR") != nullptr;
}

bool IsMagOnlyTable(const MessageTable& table, const FieldColumns& fields) {
  return fields.HasVector(NavField::kMagX) && !IsImuTable(table, fields);
}

bool IsGpsTable(const MessageTable& table, const FieldColumns& fields) {
  return (fields.Has(NavField::kLatitude) && fields.Has(NavField::kLongitude)) ||
         FindSentenceColumn(table, "GGA") != nullptr;
}

// Rows of a sentence-only table that carry `needle`; a table with decoded fields keeps all rows.
std::vector<std::size_t> StreamRows(const MessageTable& table, const Column* sentences,
                                    bool has_decoded, const std::string& needle) {
  std::vector<std::size_t> rows;
  for (std::size_t row = 0; row < table.size(); ++row) {
    if (has_decoded || !sentences ||
        (row < sentences->texts.size() &&
         sentences->texts[row].find(needle) != std::string::npos)) {
      rows.push_back(row);
    }
  }
  return rows;
}

std::vector<ClockCandidate> SelectRows(std::vector<ClockCandidate> clocks,
                                       const std::vector<std::size_t>& rows) {
  for (ClockCandidate& clock : clocks) {
    if (rows.size() == clock.times.size() && (rows.empty() || rows.back() + 1 == rows.size())) {
      continue;  // rows are 0..n-1 (increasing, distinct, the last n - 1): every time, in order
    }
    std::vector<TimeNs> selected;
    for (std::size_t row : rows)
      selected.push_back(row < clock.times.size() ? clock.times[row] : kNoTime);
    clock.times = std::move(selected);
  }
  return clocks;
}

// A vector with one or two of its three columns (a CSV export that lost
// "imu.linear_acceleration.z") is no vector: its rows would all fail as non-finite, so the missing
// column is named.
void WarnIncompleteVectors(const MessageTable& table, const std::string& what,
                           DriveMetadata& metadata) {
  const FieldColumns fields = FindFieldColumns(table);
  const bool sentences = FindSentenceColumn(table, "VNYMR") != nullptr;
  for (const auto& [x, name] :
       {std::pair{NavField::kAccelX, "accelerometer"}, std::pair{NavField::kGyroX, "gyro"},
        std::pair{NavField::kMagX, "magnetometer"}}) {
    std::string present, missing;
    for (int k = 0; k < 3; ++k) {
      const NavField axis = static_cast<NavField>(static_cast<int>(x) + k);
      if (fields.Has(axis)) {
        AppendToList(present, fields.Get(axis)->name);
      } else {
        AppendToList(missing, NavFieldName(axis) + std::string(" (") +
                                  Join(FieldAliases(axis), " / ") + ")");
      }
    }
    if (present.empty() || missing.empty()) continue;
    metadata.Warn(
        "imu-column-missing",
        what + ": " + name + " column(s) " + present + " without " + missing + ": " +
            (sentences ? "the $VNYMR sentence gives the vector" : "no row has a complete vector"));
  }
}

ImuRows GatherImuRows(const MessageTable& table) {
  ImuRows imu;
  imu.table = &table;
  const FieldColumns fields = FindFieldColumns(table);
  const Column* sentences = FindSentenceColumn(table, "VNYMR");
  imu.has_accel = fields.HasVector(NavField::kAccelX);
  imu.has_gyro = fields.HasVector(NavField::kGyroX);
  imu.has_mag = fields.HasVector(NavField::kMagX);
  imu.has_quat = fields.HasVector(NavField::kQuatX) && fields.Has(NavField::kQuatW);
  imu.has_ypr = fields.HasVector(NavField::kYawDeg);
  imu.has_sentence = sentences != nullptr;
  imu.rows = StreamRows(table, sentences, imu.has_accel || imu.has_gyro, "VNYMR");

  imu.clocks = SelectRows(TableClocks(table, fields), imu.rows);
  ApplyPlausibilityRules(imu.clocks);

  const bool sentence_only = !imu.has_accel && !imu.has_gyro;
  const std::size_t n = imu.rows.size();
  imu.accel.reserve(n);
  imu.gyro.reserve(n);
  imu.mag.reserve(n);
  imu.quat.reserve(n);
  imu.ypr_deg.reserve(n);
  imu.sentence.reserve(n);
  imu.raw.reserve(sentences ? n : 0);
  for (std::size_t row : imu.rows) {
    imu.accel.push_back(imu.has_accel ? Vector(fields, NavField::kAccelX, row) : kNaNVector);
    imu.gyro.push_back(imu.has_gyro ? Vector(fields, NavField::kGyroX, row) : kNaNVector);
    imu.mag.push_back(imu.has_mag ? Vector(fields, NavField::kMagX, row) : kNaNVector);
    imu.quat.push_back(imu.has_quat ? Eigen::Vector4d(Value(fields.Get(NavField::kQuatX), row),
                                                      Value(fields.Get(NavField::kQuatY), row),
                                                      Value(fields.Get(NavField::kQuatZ), row),
                                                      Value(fields.Get(NavField::kQuatW), row))
                                    : Eigen::Vector4d::Constant(kNaN));
    imu.ypr_deg.push_back(imu.has_ypr ? Vector(fields, NavField::kYawDeg, row) : kNaNVector);
    std::optional<VnymrSentence> parsed;
    if (sentences) {
      const std::string& text = sentences->texts[row];
      imu.raw.push_back(text);
      const VnymrResult result = ParseVnymr(text);
      if (result.ok()) {
        parsed = result.value;
        imu.forms.Count(text, result.has_checksum);
      } else if (!sentence_only && !text.empty()) {
        ++imu.sentence_failures;
        ++imu.sentence_failure_kinds[NmeaStatusName(result.status)];
      } else if (sentence_only) {
        // The row has nothing else: it is skipped below, counted by the parse problem.
        imu.skipped.Add(std::string("imu: $VNYMR ") + NmeaStatusName(result.status));
      }
    }
    imu.sentence.push_back(parsed);
  }
  return imu;
}

// ---------------------------------------------------------------------------------------------
// Units and cross-checks (IMU).

namespace {

Eigen::Vector3d SentenceVector(const double (&values)[3]) {
  return {values[0], values[1], values[2]};
}

// Median of |decoded| / |sentence| over rows with both (NaN when none).
template <typename Getter>
double SentenceRatio(const ImuRows& imu, const std::vector<Eigen::Vector3d>& decoded, Getter get,
                     double min_norm) {
  std::vector<double> ratios;
  for (std::size_t i = 0; i < decoded.size(); ++i) {
    if (!imu.sentence[i] || !decoded[i].allFinite()) continue;
    const Eigen::Vector3d s = get(*imu.sentence[i]);
    if (s.norm() > min_norm) ratios.push_back(decoded[i].norm() / s.norm());
  }
  return Median(ratios);
}

UnitDecision ForcedUnit(const std::string& unit, bool mag) {
  if (mag) {
    if (unit == "tesla") return {"tesla", 1.0, "forced by --mag-unit", ""};
    if (unit == "gauss") return {"gauss", kGaussToTesla, "forced by --mag-unit", ""};
    if (unit == "microtesla") return {"microtesla", kMicroteslaToTesla, "forced by --mag-unit", ""};
    throw Error("unknown --mag-unit '" + unit + "': expected auto, tesla, gauss or microtesla");
  }
  if (unit == "rad/s") return {"rad/s", 1.0, "forced by --gyro-unit", ""};
  if (unit == "deg/s") return {"deg/s", kDegToRad, "forced by --gyro-unit", ""};
  if (unit == "rad/s-twice") return {"rad/s-twice", kRadToDeg, "forced by --gyro-unit", ""};
  throw Error("unknown --gyro-unit '" + unit + "': expected auto, rad/s, deg/s or rad/s-twice");
}

UnitDecision DecideMagUnit(const ImuRows& imu, const std::string& option) {
  if (option != "auto") return ForcedUnit(option, true);
  const double ratio = SentenceRatio(
      imu, imu.mag, [](const VnymrSentence& s) { return SentenceVector(s.mag_gauss); }, 1e-3);
  if (std::isfinite(ratio)) {
    UnitDecision decision = MagUnitFromSentenceRatio(ratio);
    if (!decision.unit.empty()) return decision;
  }
  std::vector<double> norms;
  for (const Eigen::Vector3d& m : imu.mag) {
    if (m.allFinite()) norms.push_back(m.norm());
  }
  return MagUnitFromMagnitude(Median(norms));
}

UnitDecision DecideGyroUnit(const ImuRows& imu, const std::vector<TimeNs>& times,
                            const std::string& option) {
  if (option != "auto") return ForcedUnit(option, false);
  const double ratio = SentenceRatio(
      imu, imu.gyro, [](const VnymrSentence& s) { return SentenceVector(s.gyro_radps); }, 1e-3);
  if (std::isfinite(ratio)) {
    UnitDecision decision = GyroUnitFromSentenceRatio(ratio);
    if (!decision.unit.empty()) return decision;
  }
  if (imu.has_ypr || imu.has_quat) {
    // The onboard heading: yaw columns, else the quaternion's yaw (its sign convention is unknown,
    // so only the slope's magnitude is used).
    std::vector<double> down, heading;
    for (std::size_t i = 0; i < imu.gyro.size(); ++i) {
      down.push_back(imu.gyro[i].z());
      heading.push_back(imu.has_ypr ? imu.ypr_deg[i].x() * kDegToRad
                                    : QuaternionToYawPitchRoll(imu.quat[i]).x());
    }
    UnitDecision decision = GyroUnitFromHeadingRate(down, heading, times);
    if (!imu.has_ypr && !decision.unit.empty() && decision.unit != "rad/s") {
      // A quaternion built from degrees fed as radians (ampomah-i) turns 57x too fast and looks
      // exactly like a gyro pi/180 too small: from the quaternion alone, warn and change nothing.
      return {"rad/s", 1.0,
              decision.reason +
                  " (against the orientation quaternion, which may itself be "
                  "scaled: not changed; use --gyro-unit to correct the gyro)",
              "gyro-scale-suspected"};
    }
    if (!decision.unit.empty()) return decision;
  }
  std::vector<double> norms, horizontal;
  for (std::size_t i = 0; i < imu.gyro.size(); ++i) {
    if (imu.gyro[i].allFinite()) norms.push_back(imu.gyro[i].norm());
    if (imu.accel[i].allFinite()) horizontal.push_back(imu.accel[i].head<2>().norm());
  }
  return GyroUnitFromMagnitude(norms, horizontal);
}

// Rows where decoded accel / gyro / mag differ from the sentence (after unit conversion) by more
// than the sentence's printed resolution allows.
struct CrossCheck {
  std::size_t compared = 0;
  std::size_t accel = 0, gyro = 0, mag = 0;
};

bool Differs(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double absolute) {
  if (!a.allFinite() || !b.allFinite()) return false;
  return ((a - b).array().abs() > absolute + 1e-3 * b.array().abs()).any();
}

CrossCheck CrossCheckSentences(const ImuRows& imu, double mag_to_tesla, double gyro_to_radps) {
  CrossCheck check;
  for (std::size_t i = 0; i < imu.rows.size(); ++i) {
    if (!imu.sentence[i]) continue;
    const VnymrSentence& s = *imu.sentence[i];
    if (!imu.accel[i].allFinite() && !imu.gyro[i].allFinite() && !imu.mag[i].allFinite()) continue;
    ++check.compared;
    // Tolerances: one unit of the sentence's last printed digit (+00.471, +00.000720, +00.2457).
    check.accel += Differs(imu.accel[i], SentenceVector(s.accel_mps2), 1.5e-3);
    check.gyro += Differs(imu.gyro[i] * gyro_to_radps, SentenceVector(s.gyro_radps), 1.5e-5);
    check.mag +=
        Differs(imu.mag[i] * mag_to_tesla * kTeslaToGauss, SentenceVector(s.mag_gauss), 1.5e-4);
  }
  return check;
}

void ReportCrossCheck(const CrossCheck& check, const std::string& table, DriveMetadata& metadata) {
  if (check.compared == 0) return;
  const std::size_t worst = std::max({check.accel, check.gyro, check.mag});
  if (worst == 0) return;
  metadata.Warn("imu-sentence-mismatch",
                table + ": of " + Count(check.compared) +
                    " rows with both decoded fields and a $VNYMR sentence, the decoded accel "
                    "differs in " +
                    Count(check.accel) + ", gyro in " + Count(check.gyro) + ", mag in " +
                    Count(check.mag) +
                    " (beyond the sentence's printed resolution); the decoded fields are used");
}

// ---------------------------------------------------------------------------------------------
// Onboard attitude of a row: the $VNYMR sentence first, then yaw/pitch/roll columns, then the
// orientation quaternion (assumed to hold the VN-100's NED Euler angles, as lab4 drivers build it).
OnboardAttitude RowOnboard(const ImuRows& imu, std::size_t i, SensorMounting mounting,
                           bool quaternion_usable) {
  if (imu.sentence[i]) {
    const VnymrSentence& s = *imu.sentence[i];
    return OnboardFromVn100(mounting, s.yaw_deg, s.pitch_deg, s.roll_deg);
  }
  if (imu.has_ypr && imu.ypr_deg[i].allFinite()) {
    return OnboardFromVn100(mounting, imu.ypr_deg[i].x(), imu.ypr_deg[i].y(), imu.ypr_deg[i].z());
  }
  if (quaternion_usable && imu.quat[i].allFinite() && imu.quat[i].norm() > 0.5) {
    const Eigen::Vector3d ypr = QuaternionToYawPitchRoll(imu.quat[i]) * kRadToDeg;
    return OnboardFromVn100(mounting, ypr.x(), ypr.y(), ypr.z());
  }
  return {};
}

// ampomah-i rule: check the quaternion against the sentence; a quaternion made from degrees fed as
// radians (or one that disagrees) is not used.
bool QuaternionUsable(const ImuRows& imu, const std::string& table, DriveMetadata& metadata) {
  if (!imu.has_quat) return false;
  std::size_t compared = 0, degrees = 0, disagree = 0;
  for (std::size_t i = 0; i < imu.rows.size() && compared < 200; ++i) {
    if (!imu.sentence[i] || !imu.quat[i].allFinite() || imu.quat[i].norm() < 0.5) continue;
    ++compared;
    const VnymrSentence& s = *imu.sentence[i];
    if (QuaternionFromDegreesAsRadians(imu.quat[i], s.yaw_deg, s.pitch_deg, s.roll_deg)) {
      ++degrees;
      continue;
    }
    const Eigen::Vector3d ypr = QuaternionToYawPitchRoll(imu.quat[i]) * kRadToDeg;
    if (std::abs(WrapAngle((ypr.x() - s.yaw_deg) * kDegToRad)) > 2.0 * kDegToRad) ++disagree;
  }
  if (compared == 0) {
    if (!imu.has_sentence && !imu.has_ypr) {
      metadata.Warn("onboard-from-quaternion",
                    table +
                        ": onboard yaw/pitch/roll taken from imu.orientation, read as the "
                        "VN-100's NED Euler angles (yaw = compass heading)");
    }
    return true;
  }
  if (degrees * 2 > compared) {
    metadata.Warn("onboard-quaternion-degrees",
                  table +
                      ": imu.orientation was built from the $VNYMR angles in degrees fed as "
                      "radians (" +
                      Count(degrees) + " of " + Count(compared) +
                      " rows checked); ignored, the sentence's yaw/pitch/roll are used");
    return false;
  }
  if (disagree * 2 > compared) {
    metadata.Warn("onboard-quaternion-mismatch",
                  table + ": imu.orientation disagrees with the $VNYMR yaw by more than 2 deg in " +
                      Count(disagree) + " of " + Count(compared) +
                      " rows checked; ignored, the sentence's yaw/pitch/roll are used");
    return false;
  }
  return true;
}

}  // namespace

ImuPart BuildImuPart(const ImuRows& imu, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  ImuPart part;
  part.clock = ChooseClock(imu.clocks, options.imu_clock, what);
  WarnClock(part.clock, metadata);
  const std::vector<TimeNs>& times = imu.clocks[part.clock.index].times;
  part.mag_unit = imu.has_mag ? DecideMagUnit(imu, options.mag_unit)
                              : UnitDecision{"gauss", kGaussToTesla, "from $VNYMR (gauss)", ""};
  part.gyro_unit = imu.has_gyro ? DecideGyroUnit(imu, times, options.gyro_unit)
                                : UnitDecision{"rad/s", 1.0, "from $VNYMR (rad/s)", ""};
  ReportCrossCheck(CrossCheckSentences(imu, part.mag_unit.to_si, part.gyro_unit.to_si), what,
                   metadata);
  if (imu.sentence_failures > 0) {
    std::string kinds;
    for (const auto& [kind, n] : imu.sentence_failure_kinds)
      AppendToList(kinds, Count(n) + " " + kind);
    metadata.Warn("imu-sentence-unparsed", what + ": " + Count(imu.sentence_failures) +
                                               " rows have decoded fields but an unusable $VNYMR "
                                               "sentence (" +
                                               kinds + "); their decoded fields are kept");
  }
  ReportSentenceForms(imu.forms, "imu", "$VNYMR", what, metadata);
  const bool quaternion_usable = QuaternionUsable(imu, what, metadata);
  const SensorMounting mounting = options.mounting;
  const bool sentence_only = !imu.has_accel && !imu.has_gyro;

  std::vector<TimeNs> row_times;
  std::vector<ImuSample>& rows = part.samples;  // filtered in place below
  std::vector<std::string_view> raws;
  row_times.reserve(imu.rows.size());
  rows.reserve(imu.rows.size());
  raws.reserve(imu.has_sentence ? imu.rows.size() : 0);
  SkipCounts skipped = imu.skipped;
  for (std::size_t i = 0; i < imu.rows.size(); ++i) {
    if (sentence_only && !imu.sentence[i]) continue;  // counted while gathering
    Eigen::Vector3d accel = imu.accel[i], gyro = imu.gyro[i] * part.gyro_unit.to_si;
    Eigen::Vector3d mag = imu.mag[i] * part.mag_unit.to_si;
    if (imu.sentence[i]) {  // rows with only a sentence are filled from it
      const VnymrSentence& s = *imu.sentence[i];
      if (!imu.has_accel) accel = SentenceVector(s.accel_mps2);
      if (!imu.has_gyro) gyro = SentenceVector(s.gyro_radps);
      if (!imu.has_mag) mag = SentenceVector(s.mag_gauss) * kGaussToTesla;
    }
    const bool mag_expected = imu.has_mag || imu.sentence[i].has_value();
    if (!accel.allFinite() || !gyro.allFinite() || (mag_expected && !mag.allFinite())) {
      skipped.Add("imu: non-finite field");
      continue;
    }
    ImuSample sample;
    sample.time_ns = times[i];
    sample.accel_mps2 = SensorToVehicle(mounting, accel);
    sample.gyro_radps = SensorToVehicle(mounting, gyro);
    if (mag_expected) sample.mag_tesla = SensorToVehicle(mounting, mag);
    sample.onboard = RowOnboard(imu, i, mounting, quaternion_usable);
    rows.push_back(sample);
    row_times.push_back(times[i]);
    if (imu.has_sentence) raws.push_back(imu.raw[i]);
  }
  const TimelineFilter filter = FilterTimeline(row_times);
  for (const auto& [kind, n] : filter.skipped.counts()) skipped.Add("imu: " + kind, n);
  part.raw.reserve(imu.has_sentence ? filter.kept.size() : 0);
  std::size_t kept = 0;
  for (std::size_t k : filter.kept) {  // increasing, so rows[kept] is never read again
    rows[kept++] = rows[k];
    if (imu.has_sentence) part.raw.emplace_back(raws[k]);
  }
  rows.resize(kept);
  metadata.skipped.Merge(skipped);
  return part;
}

// ---------------------------------------------------------------------------------------------
// Separate magnetometer topics (sensor_msgs/MagneticField): merged into the IMU by time.

MagPart BuildMagPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  MagPart part;
  ImuRows rows;  // reuse the row gathering for the clock and the unit rule
  rows.table = &table;
  const FieldColumns fields = FindFieldColumns(table);
  for (std::size_t row = 0; row < table.size(); ++row) {
    rows.rows.push_back(row);
    rows.mag.push_back(Vector(fields, NavField::kMagX, row));
    rows.sentence.emplace_back();
  }
  rows.has_mag = true;
  std::vector<ClockCandidate> clocks = TableClocks(table, fields);
  ApplyPlausibilityRules(clocks);
  const ClockChoice clock = ChooseClock(clocks, options.imu_clock, what);
  WarnClock(clock, metadata);
  const UnitDecision unit = DecideMagUnit(rows, options.mag_unit);
  if (!unit.warning.empty()) metadata.Warn(unit.warning, what + ": " + unit.reason);
  const TimelineFilter filter = FilterTimeline(clocks[clock.index].times);
  for (const auto& [kind, n] : filter.skipped.counts()) metadata.skipped.Add("mag: " + kind, n);
  for (std::size_t k : filter.kept) {
    if (!rows.mag[k].allFinite()) {
      metadata.skipped.Add("mag: non-finite field");
      continue;
    }
    part.times.push_back(clocks[clock.index].times[k]);
    part.mag_tesla_vehicle.push_back(SensorToVehicle(options.mounting, rows.mag[k] * unit.to_si));
  }
  metadata.Warn("mag-separate-topic", what + ": magnetometer on its own topic (clock " +
                                          clock.name + "), merged into the IMU by nearest time");
  return part;
}

// Each IMU sample takes the nearest magnetometer sample within half the larger median period.
void MergeMagByTime(const MagPart& mag, ImuSeries& imu, DriveMetadata& metadata) {
  if (mag.times.empty()) return;
  std::vector<TimeNs> imu_times;
  for (const ImuSample& s : imu.samples) imu_times.push_back(s.time_ns);
  const double period_s = std::max(1.0 / std::max(MedianRateHz(imu_times), 1e-9),
                                   1.0 / std::max(MedianRateHz(mag.times), 1e-9));
  const TimeNs window = SecondsToNanos(0.5 * std::min(period_s, 10.0));
  std::size_t unmatched = 0;
  for (ImuSample& sample : imu.samples) {
    auto it = std::lower_bound(mag.times.begin(), mag.times.end(), sample.time_ns);
    std::size_t best = mag.times.size();
    TimeNs best_dt = window + 1;
    for (auto candidate : {it, it == mag.times.begin() ? it : it - 1}) {
      if (candidate == mag.times.end()) continue;
      const TimeNs dt = std::abs(*candidate - sample.time_ns);
      if (dt < best_dt) {
        best_dt = dt;
        best = static_cast<std::size_t>(candidate - mag.times.begin());
      }
    }
    if (best < mag.times.size()) {
      sample.mag_tesla = mag.mag_tesla_vehicle[best];
    } else {
      ++unmatched;
    }
  }
  if (unmatched > 0) {
    metadata.Warn("mag-unmatched", Count(unmatched) +
                                       " IMU samples have no magnetometer sample "
                                       "within half a period; their field is NaN");
  }
}

}  // namespace nav::assembly
