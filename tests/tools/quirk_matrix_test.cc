// The real-log quirks of docs/loading.md ("Real-log quirks") end to end: a simulated drive with
// truth is written with one quirk (nav/sim/quirks.h, the writers nav simulate --quirk uses), then
// loaded as a user's log is, `nav inspect` must name what it detected or fixed, and the
// closed-form and optimised estimates nav compare makes must stay as close to the truth as the
// same drive written without the quirk (heading, speed, position; margins below). A quirk the
// loader cannot fix safely must be warned with the option that fixes it, and that option must
// give the clean result.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "commands.h"
#include "common/command_output.h"
#include "common/test_support.h"
#include "nav/io/assembly/drive_assembler.h"
#include "nav/io/assembly/load.h"
#include "nav/pipeline/comparison.h"
#include "nav/sim/drive_files.h"
#include "nav/sim/quirks.h"
#include "nav/sim/route.h"

namespace nav {
namespace {

// About 2 min: three stops, four turns, a U-turn, speeds to 12 m/s.
constexpr const char* kRoute =
    "yaw_deg 30\nspeed 12\nstop 6\nstraight 120\nturn left 15 90\nstraight 150\nturn right 20 "
    "90\nstraight 120\nstop 10\nuturn left 10\nstraight 150\nturn left 15 90\nstop 5\n";

// What the estimates achieve against the truth (nav compare's truth/* rows).
struct Errors {
  double heading_closed_deg, heading_opt_deg;  // truth/heading_full_rms
  double speed_closed_mps, speed_opt_mps;      // truth/speed_rmse
  double position_closed_m, position_opt_m;    // truth/position_rms
  std::string Describe() const {
    char text[256];
    std::snprintf(text, sizeof(text),
                  "heading %.2f / %.2f deg, speed %.3f / %.3f m/s, position %.2f / %.2f m "
                  "(closed-form / optimised)",
                  heading_closed_deg, heading_opt_deg, speed_closed_mps, speed_opt_mps,
                  position_closed_m, position_opt_m);
    return text;
  }
};

Errors Estimate(const Drive& drive, const sim::Truth& truth) {
  closed_form::ClosedFormOptions closed_options;
  closed_options.threads = 1;
  closed_form::ClosedFormResult closed;
  closed_form::ClosedFormPipeline(closed_options).Run(&drive, drive, &closed);
  const pipeline::OptimiseSettings settings;  // not `{}`: GCC 12 warns maybe-uninitialized
  const pipeline::OptimiseResult optimised = pipeline::RunOptimisePipeline(drive, settings);
  pipeline::CompareOptions compare;
  compare.outages = false;
  const pipeline::ComparisonTable table =
      pipeline::CompareClosedFormAndOptimised(closed, optimised, compare, &truth);
  const auto row = [&](const char* metric) {
    const pipeline::ComparisonRow* r = table.Find("truth", metric);
    return r ? *r : pipeline::ComparisonRow{};
  };
  const pipeline::ComparisonRow h = row("heading_full_rms"), s = row("speed_rmse"),
                                p = row("position_rms");
  return {h.closed_form, h.optimised, s.closed_form, s.optimised, p.closed_form, p.optimised};
}

sim::SimulationConfig Config() {
  sim::SimulationConfig config;
  config.seed = 11;
  config.lead_in_s = 8.0;
  config.lead_out_s = 4.0;
  return config;
}

// The simulation of a set of recording quirks (cached: several cases share one).
const sim::SimulatedDrive& Simulated(const std::vector<std::string>& recording_quirks) {
  static std::map<std::vector<std::string>, sim::SimulatedDrive> cache;
  auto it = cache.find(recording_quirks);
  if (it == cache.end()) {
    const sim::Route route = sim::ParseRouteText(kRoute, "quirks", 12.0);
    it = cache.emplace(recording_quirks, sim::SimulateWithQuirks(Config(), route, recording_quirks))
             .first;
  }
  return it->second;
}

bool IsRecordingQuirk(const std::string& quirk) {
  return quirk == "imu-1hz" || quirk == "gps-sparse" || quirk == "mount-backward" ||
         quirk == "hour-gap";
}

struct Written {
  std::vector<std::string> paths;
  const sim::SimulatedDrive* sim = nullptr;
};

Written Write(const std::string& name, const std::string& format,
              const std::vector<std::string>& quirks) {
  std::vector<std::string> recording;
  for (const std::string& q : quirks) {
    if (IsRecordingQuirk(q)) recording.push_back(q);
  }
  Written out;
  out.sim = &Simulated(recording);
  sim::DriveFileOptions options;
  options.format = format;
  options.directory = testing::ScratchDir("QuirkMatrix." + name);
  options.name = "drive";
  options.bag_compression = "none";
  options.quirks = quirks;
  out.paths = sim::WriteDriveFiles(out.sim->drive, options);
  return out;
}

// The clean drive in one format: the reference every quirk is held to.
const Errors& CleanErrors(const std::string& format) {
  static std::map<std::string, Errors> cache;
  auto it = cache.find(format);
  if (it == cache.end()) {
    const Written clean = Write("clean_" + format, format, {});
    it = cache.emplace(format, Estimate(LoadDrive(clean.paths, {}), clean.sim->truth)).first;
  }
  return it->second;
}

// The reference for one recording segment: the simulated samples inside it alone, written
// without the quirk.
Errors SegmentReference(const sim::SimulatedDrive& sim, const RecordingSegment& segment,
                        const std::string& format, const std::string& name) {
  Drive part = sim.drive;
  const auto inside = [&](TimeNs t) { return t >= segment.start_ns && t <= segment.end_ns; };
  part.imu.samples.clear();
  part.gps.fixes.clear();
  part.imu.raw_sentences.clear();
  part.gps.raw_sentences.clear();
  for (std::size_t i = 0; i < sim.drive.imu.size(); ++i) {
    if (!inside(sim.drive.imu.samples[i].time_ns)) continue;
    part.imu.samples.push_back(sim.drive.imu.samples[i]);
    if (i < sim.drive.imu.raw_sentences.size()) {
      part.imu.raw_sentences.push_back(sim.drive.imu.raw_sentences[i]);
    }
  }
  for (std::size_t i = 0; i < sim.drive.gps.size(); ++i) {
    if (!inside(sim.drive.gps.fixes[i].time_ns)) continue;
    part.gps.fixes.push_back(sim.drive.gps.fixes[i]);
    if (i < sim.drive.gps.raw_sentences.size()) {
      part.gps.raw_sentences.push_back(sim.drive.gps.raw_sentences[i]);
    }
  }
  sim::DriveFileOptions options;
  options.format = format;
  options.directory = testing::ScratchDir("QuirkMatrix." + name);
  options.bag_compression = "none";
  return Estimate(LoadDrive(sim::WriteDriveFiles(part, options), {}), sim.truth);
}

struct QuirkCase {
  std::string quirk;
  std::string format;
  // Warning codes `nav inspect` must print ("[code]"), and codes it must not.
  std::vector<std::string> warnings;
  std::vector<std::string> absent = {};
  // The chosen clocks (StreamInfo.clock), "" = not checked.
  std::string imu_clock = "", gps_clock = "";
  // The estimates: held to the clean drive's (kClean), to loose bounds because the recording
  // itself is poorer (kDegraded: the loader can only report it), or not checked on the default
  // load (kWrong: the warning names the option that fixes it, checked instead).
  enum class Result { kClean, kDegraded, kWrong } result = Result::kClean;
  // A loader option the warning names, that must give the clean result (mount-backward).
  std::string fix_mounting = "";
  // Recording segments the log holds: each loaded alone (--segment N) must give the clean
  // result (hour-gap).
  int segments = 0;
  // Text the report must hold.
  std::vector<std::string> texts = {};
};

// How gtest and ctest name a case's parameter (instead of its bytes).
void PrintTo(const QuirkCase& c, std::ostream* out) {
  *out << (c.quirk.empty() ? "clean" : c.quirk) << " (" << c.format << ")";
}

std::string CaseName(const ::testing::TestParamInfo<QuirkCase>& info) {
  std::string name =
      (info.param.quirk.empty() ? "clean" : info.param.quirk) + "_" + info.param.format;
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

class QuirkMatrix : public ::testing::TestWithParam<QuirkCase> {};

// Margins over the clean drive's errors: the quirk may cost a little (a clock with a coarser
// grid, sentences re-parsed), never a wrong answer.
constexpr double kHeadingMarginDeg = 1.0, kSpeedMarginMps = 0.06, kPositionMarginM = 1.0;
// Bounds for a recording the loader can only report (a 1 Hz IMU): the optimised estimates.
constexpr double kDegradedHeadingDeg = 5.0, kDegradedSpeedMps = 1.0, kDegradedPositionM = 5.0;

void ExpectCloseToClean(const Errors& got, const Errors& clean) {
  SCOPED_TRACE("quirk: " + got.Describe() + "; clean: " + clean.Describe());
  EXPECT_LE(got.heading_closed_deg, clean.heading_closed_deg + kHeadingMarginDeg);
  EXPECT_LE(got.heading_opt_deg, clean.heading_opt_deg + kHeadingMarginDeg);
  EXPECT_LE(got.speed_closed_mps, clean.speed_closed_mps + kSpeedMarginMps);
  EXPECT_LE(got.speed_opt_mps, clean.speed_opt_mps + kSpeedMarginMps);
  EXPECT_LE(got.position_closed_m, clean.position_closed_m + kPositionMarginM);
  EXPECT_LE(got.position_opt_m, clean.position_opt_m + kPositionMarginM);
}

TEST_P(QuirkMatrix, IsDetectedAndTheEstimatesMatchTheCleanDrive) {
  const QuirkCase& c = GetParam();
  // GIVEN the simulated drive written with the quirk
  const Written written =
      Write(c.quirk + "_" + c.format, c.format,
            c.quirk.empty() ? std::vector<std::string>{} : std::vector<std::string>{c.quirk});
  // WHEN a user inspects it
  int status = -1;
  const std::string report = testing::CommandOutput(cli::RunInspect, written.paths, &status);
  EXPECT_EQ(status, 0);
  for (const std::string& code : c.warnings) {
    EXPECT_NE(report.find("[" + code + "]"), std::string::npos) << code << "\n" << report;
  }
  for (const std::string& text : c.texts) {
    EXPECT_NE(report.find(text), std::string::npos) << text << "\n" << report;
  }
  for (const std::string& code : c.absent) {
    EXPECT_EQ(report.find("[" + code + "]"), std::string::npos) << code << "\n" << report;
  }
  // THEN every sample is there, in SI units and on the right clock
  const Drive drive = LoadDrive(written.paths, {});
  const Drive& truth_drive = written.sim->drive;
  EXPECT_EQ(drive.imu.size(), truth_drive.imu.size()) << report;
  EXPECT_EQ(drive.gps.size(), truth_drive.gps.size()) << report;
  EXPECT_EQ(drive.metadata.skipped.Total(), 0u) << report;
  if (!c.imu_clock.empty()) {
    EXPECT_EQ(drive.metadata.imu.clock, c.imu_clock) << report;
  }
  if (!c.gps_clock.empty()) {
    EXPECT_EQ(drive.metadata.gps.clock, c.gps_clock) << report;
  }
  ASSERT_FALSE(drive.imu.empty());
  EXPECT_EQ(drive.imu.samples.front().time_ns, truth_drive.imu.samples.front().time_ns);
  EXPECT_EQ(drive.imu.samples.back().time_ns, truth_drive.imu.samples.back().time_ns);
  EXPECT_NEAR(drive.imu.samples[100].mag_tesla.norm(),
              truth_drive.imu.samples[100].mag_tesla.norm(),
              1e-7);  // gauss and tesla both stored in tesla
  // AND the estimates are as good as the clean drive's
  const Errors clean = CleanErrors(c.format);
  const Errors got = Estimate(drive, written.sim->truth);
  std::cout << "quirk '" << c.quirk << "' (" << c.format << "): " << got.Describe() << "\n";
  if (c.result == QuirkCase::Result::kClean) {
    ExpectCloseToClean(got, clean);
  } else if (c.result == QuirkCase::Result::kDegraded) {
    // Poorer, but not garbage: the optimised side stays near the truth.
    SCOPED_TRACE("quirk: " + got.Describe() + "; clean: " + clean.Describe());
    EXPECT_LE(got.heading_opt_deg, kDegradedHeadingDeg);
    EXPECT_LE(got.speed_opt_mps, kDegradedSpeedMps);
    EXPECT_LE(got.position_opt_m, kDegradedPositionM);
  }
  if (c.result == QuirkCase::Result::kWrong) {
    // nav compare itself says so before its table (the user may never run nav inspect).
    std::vector<std::string> args = {"--out", written.paths.front() + ".compare", "--outage-metric",
                                     "false"};
    for (const std::string& path : written.paths) {
      args.insert(args.end(), {"--drive", path});
    }
    const std::string compare = testing::CommandOutput(cli::RunCompare, args, &status);
    for (const std::string& code : c.warnings) {
      EXPECT_NE(compare.find("warning (drive log) " + code + ": "), std::string::npos) << code;
    }
  }
  if (!c.fix_mounting.empty()) {
    LoadOptions fixed;
    fixed.mounting = SensorMounting::kBackwardFrd;
    ExpectCloseToClean(Estimate(LoadDrive(written.paths, fixed), written.sim->truth), clean);
  }
  std::size_t imu_in_segments = 0;
  for (int segment = 1; segment <= c.segments; ++segment) {
    SCOPED_TRACE("--segment " + std::to_string(segment));
    LoadOptions one;
    one.segment = segment;
    const Drive part = LoadDrive(written.paths, one);
    EXPECT_TRUE(part.metadata.HasWarning("segment-selected"));
    EXPECT_EQ(part.metadata.segments.size(), 1u);
    imu_in_segments += part.imu.size();
    ASSERT_EQ(part.metadata.segments.size(), 1u);
    ExpectCloseToClean(Estimate(part, written.sim->truth),
                       SegmentReference(*written.sim, part.metadata.segments[0], c.format,
                                        c.quirk + "_segment" + std::to_string(segment)));
  }
  if (c.segments > 0) {
    EXPECT_EQ(imu_in_segments, drive.imu.size());
    LoadOptions beyond;
    beyond.segment = c.segments + 1;
    EXPECT_NE(testing::ErrorOf([&] { LoadDrive(written.paths, beyond); }).find("--segment"),
              std::string::npos);
  }
}

using R = QuirkCase::Result;
INSTANTIATE_TEST_SUITE_P(
    RealLogQuirks, QuirkMatrix,
    ::testing::Values(
        QuirkCase{"", "bag", {"mag-unit-gauss"}, {}, "header.stamp", "Header.stamp"},
        QuirkCase{"mag-tesla", "bag", {}, {"mag-unit-gauss"}},
        QuirkCase{"bytes-repr", "bag", {}, {"imu-sentence-unparsed"}},
        QuirkCase{"no-checksum", "db3", {}, {"imu-sentence-unparsed"}},
        QuirkCase{"stamp-midnight",
                  "bag",
                  {"clock-seconds-since-midnight"},
                  {},
                  "record time",
                  "record time"},
        QuirkCase{"stamp-zero", "db3", {"clock-zero-stamps"}, {}, "record time", "record time"},
        QuirkCase{"stamp-nsecs-seconds",
                  "mcap",
                  {"clock-nsecs-holds-seconds"},
                  {},
                  "record time",
                  "record time"},
        QuirkCase{"record-bunched", "bag", {"clock-record-bunched"}, {}, "header.stamp"},
        QuirkCase{"utc-day-off", "bag", {"clock-off-by-days"}},
        // The ROS2 drivers store `string utc`: read as text, the same rule rejects it.
        QuirkCase{"utc-day-off", "db3", {"clock-off-by-days"}, {}, "header.stamp", "header.stamp"},
        QuirkCase{"utc-day-off", "mcap", {"clock-off-by-days"}, {}, "header.stamp", "header.stamp"},
        QuirkCase{"split-files", "bag", {}}, QuirkCase{"topic-no-slash", "mcap", {}},
        QuirkCase{"hour-gap", "bag", {"recording-segments"}, {}, "", "", R::kWrong, "", 2},
        QuirkCase{"imu-1hz", "bag", {"imu-low-rate"}, {}, "", "", R::kDegraded},
        QuirkCase{"gps-sparse", "bag", {}, {}, "", "", R::kClean, "", 0, {"rate 0.78 Hz"}},
        QuirkCase{"gyro-rad-twice", "bag", {"gyro-rad-twice"}},
        QuirkCase{"mount-backward",
                  "bag",
                  {"mounting-backward-suspected"},
                  {},
                  "",
                  "",
                  R::kWrong,
                  "backward"},
        QuirkCase{"csv-headerless-spill", "csv", {"csv-headerless", "csv-sentence-rejoined"}},
        QuirkCase{"csv-crlf", "csv", {}}, QuirkCase{"csv-covariance-tuples", "csv", {}}),
    CaseName);

// The backward-mounting rule on a real drive: read as recorded it is forward and not flagged;
// read as if the sensor faced backward it is flagged.
TEST(QuirkMatrixRealData, RealDriveReadsForwardAndIsFlaggedWhenReadBackward) {
  NAV_REQUIRE_SHARED(ramirez, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  for (const SensorMounting mounting :
       {SensorMounting::kForwardFrd, SensorMounting::kBackwardFrd}) {
    const bool backward = mounting == SensorMounting::kBackwardFrd;
    SCOPED_TRACE(backward ? "--mounting backward" : "--mounting forward");
    LoadOptions options;
    options.mounting = mounting;
    options.msg_paths.push_back(msg);
    const Drive drive = LoadDrive({ramirez}, options);
    EXPECT_EQ(drive.metadata.HasWarning("mounting-backward-suspected"), backward);
    const UnitDecision decision = MountingFromSpeedChanges(drive.imu, drive.gps);
    EXPECT_EQ(decision.unit, backward ? "reversed" : "forward") << decision.reason;
  }
}

TEST(QuirkOptions, UnknownAndMisplacedQuirksAreErrorsNamingTheChoices) {
  EXPECT_NE(testing::ErrorOf([] {
              sim::CheckQuirks({"stamp-sideways"}, "bag");
            }).find("expected one of mag-tesla, bytes-repr"),
            std::string::npos);
  EXPECT_NE(testing::ErrorOf([] { sim::CheckQuirks({"csv-crlf"}, "bag"); }).find("--format csv"),
            std::string::npos);
  EXPECT_EQ(testing::ErrorOf([] {
              sim::CheckQuirks({"csv-crlf", "hour-gap"}, "csv");
            }),
            "(no error)");
}

}  // namespace
}  // namespace nav
