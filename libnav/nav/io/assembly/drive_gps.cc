// AssembleDrive, steps 2-4 for GPS tables: rows, clocks, fixes (drive_parts.h).
#include "nav/io/assembly/drive_parts.h"

namespace nav::assembly {

// ---------------------------------------------------------------------------------------------
// GPS.

namespace {

// NavSatFix status (-1 no fix, 0 fix, 1 SBAS, 2 GBAS) as a GGA quality (0 invalid, 1 GPS, 2 DGPS).
int QualityFromNavSatStatus(double status) {
  if (!std::isfinite(status)) return -1;
  if (status < 0) return 0;
  return status == 0 ? 1 : 2;
}

// The GPS clocks: the table's, then the UTC field and the GGA time of day dated by the first
// plausible of them (patel-avish: UTC = hhmmss; ampomah-i: UTC a day off; GGA hhmmss.ss).
std::vector<ClockCandidate> GpsClockCandidates(const MessageTable& table,
                                               const FieldColumns& fields,
                                               const std::vector<std::size_t>& rows,
                                               const std::vector<GgaResult>& parsed) {
  std::vector<ClockCandidate> clocks = SelectRows(TableClocks(table, fields), rows);
  const std::vector<TimeNs> reference = DateReference(clocks);
  if (const std::optional<Column> utc = UtcFieldNumbers(table, fields, rows)) {
    clocks.push_back(UtcFieldCandidate(*utc, reference));
  }
  if (!parsed.empty() && !reference.empty()) {
    ClockCandidate gga{"GGA time of day", ClockKind::kSentence, {}, "", ""};
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const bool usable = parsed[i].ok() && std::isfinite(parsed[i].value.utc_time_of_day_s) &&
                          reference[i] != kNoTime;
      gga.times.push_back(usable ? TimeOfDayNear(parsed[i].value.utc_time_of_day_s, reference[i])
                                 : kNoTime);
    }
    clocks.push_back(gga);
  }
  return clocks;
}

}  // namespace

GpsPart BuildGpsPart(const MessageTable& table, const LoadOptions& options, const std::string& what,
                     DriveMetadata& metadata) {
  GpsPart part;
  const FieldColumns fields = FindFieldColumns(table);
  const Column* sentences = FindSentenceColumn(table, "GGA");
  const bool has_decoded = fields.Has(NavField::kLatitude) && fields.Has(NavField::kLongitude);
  const std::vector<std::size_t> rows = StreamRows(table, sentences, has_decoded, "GGA,");

  std::vector<GgaResult> parsed;
  SentenceForms forms;
  for (std::size_t row : rows) {
    if (!sentences) continue;
    parsed.push_back(ParseGga(sentences->texts[row]));
    if (parsed.back().ok()) forms.Count(sentences->texts[row], parsed.back().has_checksum);
  }
  ReportSentenceForms(forms, "gps", "GGA", what, metadata);
  std::vector<ClockCandidate> clocks = GpsClockCandidates(table, fields, rows, parsed);
  ApplyPlausibilityRules(clocks);
  part.clock = ChooseClock(clocks, options.gps_clock, what);
  WarnClock(part.clock, metadata);
  const std::vector<TimeNs>& times = clocks[part.clock.index].times;

  std::vector<GpsFix> candidates;
  std::vector<TimeNs> candidate_times;
  std::vector<std::string> raws;
  std::size_t mismatched = 0, compared = 0, utm_disagree = 0;
  double worst_utm_m = 0.0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::size_t row = rows[i];
    GpsFix fix;
    const GgaSentence* gga = !parsed.empty() && parsed[i].ok() ? &parsed[i].value : nullptr;
    if (has_decoded) {
      fix.latitude_deg = Value(fields.Get(NavField::kLatitude), row);
      fix.longitude_deg = Value(fields.Get(NavField::kLongitude), row);
      fix.altitude_m = Value(fields.Get(NavField::kAltitude), row);
      fix.hdop = Value(fields.Get(NavField::kHdop), row);
      const double quality = Value(fields.Get(NavField::kFixQuality), row);
      fix.fix_quality =
          std::isfinite(quality)
              ? static_cast<int>(quality)
              : QualityFromNavSatStatus(Value(fields.Get(NavField::kNavSatStatus), row));
      const double sats = Value(fields.Get(NavField::kSatellites), row);
      if (std::isfinite(sats)) fix.satellites = static_cast<int>(sats);
    } else if (!gga) {
      metadata.skipped.Add(std::string("gps: GGA ") + NmeaStatusName(parsed[i].status));
      continue;
    }
    if (gga) {  // fill what the decoded fields lack; cross-check what both have
      if (has_decoded && std::isfinite(fix.latitude_deg)) {
        ++compared;
        mismatched += std::abs(fix.latitude_deg - gga->latitude_deg) > 1e-6 ||
                      std::abs(fix.longitude_deg - gga->longitude_deg) > 1e-6;
      }
      if (!std::isfinite(fix.latitude_deg)) fix.latitude_deg = gga->latitude_deg;
      if (!std::isfinite(fix.longitude_deg)) fix.longitude_deg = gga->longitude_deg;
      if (!std::isfinite(fix.altitude_m)) fix.altitude_m = gga->altitude_m;
      if (!std::isfinite(fix.hdop)) fix.hdop = gga->hdop;
      if (fix.fix_quality < 0) fix.fix_quality = gga->fix_quality;
      if (fix.satellites < 0) fix.satellites = gga->satellites;
    }
    if (!std::isfinite(fix.latitude_deg) || !std::isfinite(fix.longitude_deg)) {
      metadata.skipped.Add("gps: non-finite field");
      continue;
    }
    if (fix.fix_quality == 0) {
      metadata.skipped.Add("gps: fix quality 0");
      continue;
    }
    if (fix.latitude_deg == 0.0 && fix.longitude_deg == 0.0) {
      metadata.skipped.Add("gps: zero position");
      continue;
    }
    if (std::abs(fix.latitude_deg) > 84.0 || std::abs(fix.longitude_deg) > 180.0) {
      metadata.skipped.Add("gps: position out of range");
      continue;
    }
    // UTM from latitude/longitude (GeographicLib), never from the log; the log's UTM is compared.
    const UtmCoordinate utm = LatLonToUtm(fix.latitude_deg, fix.longitude_deg);
    fix.utm_easting_m = utm.easting_m;
    fix.utm_northing_m = utm.northing_m;
    fix.utm_zone = utm.zone;
    fix.utm_northern = utm.northern;
    const double log_e = Value(fields.Get(NavField::kUtmEasting), row);
    const double log_n = Value(fields.Get(NavField::kUtmNorthing), row);
    if (std::isfinite(log_e) && std::isfinite(log_n)) {
      const double d = std::hypot(log_e - utm.easting_m, log_n - utm.northing_m);
      worst_utm_m = std::max(worst_utm_m, d);
      utm_disagree += d > 1.0;
    }
    candidates.push_back(fix);
    candidate_times.push_back(times[i]);
    raws.push_back(sentences ? sentences->texts[row] : std::string());
  }
  if (mismatched > 0) {
    metadata.Warn("gps-sentence-mismatch",
                  what + ": latitude/longitude differ from the GGA sentence in " +
                      Count(mismatched) + " of " + Count(compared) +
                      " rows; the decoded fields are used");
  }
  if (utm_disagree > 0) {
    metadata.Warn("gps-utm-mismatch",
                  what +
                      ": the log's UTM fields differ from GeographicLib's UTM of its "
                      "latitude/longitude by more than 1 m in " +
                      Count(utm_disagree) + " rows (worst " + Format("%.1f", worst_utm_m) +
                      " m); the computed UTM is used");
  }
  const TimelineFilter filter = FilterTimeline(candidate_times);
  for (const auto& [kind, n] : filter.skipped.counts()) metadata.skipped.Add("gps: " + kind, n);
  for (std::size_t k : filter.kept) {
    GpsFix fix = candidates[k];
    fix.time_ns = candidate_times[k];
    part.fixes.push_back(fix);
    if (sentences) part.raw.push_back(raws[k]);
  }
  return part;
}

// Consecutive fixes at exactly the same position: a receiver repeating a stale fix (or a parked
// car). Kept, counted and reported.
void ReportRepeatedFixes(const GpsSeries& gps, DriveMetadata& metadata) {
  std::size_t repeated = 0;
  for (std::size_t i = 1; i < gps.fixes.size(); ++i) {
    repeated += gps.fixes[i].latitude_deg == gps.fixes[i - 1].latitude_deg &&
                gps.fixes[i].longitude_deg == gps.fixes[i - 1].longitude_deg;
  }
  if (repeated > 0) {
    metadata.Warn("gps-repeated-fix",
                  Count(repeated) +
                      " fixes repeat the previous position exactly (stale fixes or a "
                      "stationary car); kept");
  }
}

}  // namespace nav::assembly
