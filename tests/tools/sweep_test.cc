// nav sweep: spec parsing and run designs, records, resume after a real SIGKILL, failing runs,
// slices merged like the Slurm backend's tasks (docs/sweep.md).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "sweep.h"

namespace nav::sweep {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// results.csv without its two timing columns (wall_s, solver_s: the only ones that differ
// between two runs of the same sweep).
std::string WithoutTimes(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> f(1);
    bool quoted = false;
    for (char c : line) {  // CSV fields, commas inside quotes kept
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) {
        f.emplace_back();
      } else {
        f.back() += c;
      }
    }
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (i != 5 && i != 6) out += f[i] + ",";
    }
    out += "\n";
  }
  return out;
}

std::string DriveSection() {
  const std::string d = testing::SourcePath("datasets/default/");
  return "[drive.embedded]\ncalibration = " + d + "circles.bag\nlog = " + d +
         "drive.bag\ntruth = " + d + "drive.truth.csv\ntruth-gps = " + d + "drive.truth_gps.csv\n";
}

SweepSpec WriteSpec(const std::string& dir, const std::string& body) {
  fs::create_directories(dir);
  const std::string path = dir + "/test.spec";
  std::ofstream(path) << body << DriveSection();
  return ReadSpec(path);
}

std::size_t Lines(const std::string& path) {
  const std::string text = Read(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(SweepSpecTest, DesignsAndDeterministicIds) {
  const std::string dir = testing::ScratchDir("SweepSpec.Designs");
  const std::string vary =
      "[vary]\ncf-cutoff = log:0.01:1:3\nvibration-threshold = lin:0:0.4:5\n"
      "cf-mode = report,first-order\n";
  const SweepSpec grid = WriteSpec(dir + "/g", "design = grid\n" + vary);
  EXPECT_EQ(grid.vary[0].values, (std::vector<std::string>{"0.01", "0.1", "1"}));
  EXPECT_EQ(grid.vary[1].values.back(), "0.4");
  const std::vector<sweep::Run> runs = GenerateRuns(grid);
  EXPECT_EQ(runs.size(), 3u * 5u * 2u);
  std::set<std::string> ids;
  for (const sweep::Run& r : runs) ids.insert(r.id);
  EXPECT_EQ(ids.size(), runs.size());
  // The same spec gives the same ids; another base value changes them.
  EXPECT_EQ(GenerateRuns(WriteSpec(dir + "/g2", "design = grid\n" + vary))[7].id, runs[7].id);
  EXPECT_NE(GenerateRuns(WriteSpec(dir + "/g3", "[base]\nmin-stationary = 4\n" + vary))[7].id,
            runs[7].id);
  // One at a time: the base (middle values), then 2 + 4 + 1 other values.
  const SweepSpec oat = WriteSpec(dir + "/o", "design = oat\n" + vary);
  const std::vector<sweep::Run> oat_runs = GenerateRuns(oat);
  ASSERT_EQ(oat_runs.size(), 1u + 2u + 4u + 1u);
  EXPECT_EQ(oat_runs[0].values[0].second, "0.1");
  EXPECT_EQ(oat_runs[0].values[1].second, "0.2");
  // Latin hypercube: each parameter takes one value in each of the N strata of its range.
  const SweepSpec lhs = WriteSpec(dir + "/l", "design = lhs\nsamples = 10\nseed = 3\n" + vary);
  const std::vector<sweep::Run> lhs_runs = GenerateRuns(lhs);
  ASSERT_EQ(lhs_runs.size(), 10u);
  std::set<int> strata;
  for (const sweep::Run& r : lhs_runs)
    strata.insert(static_cast<int>(std::stod(r.values[1].second) / 0.04));
  EXPECT_EQ(strata.size(), 10u);
  std::set<int> log_strata;
  for (const sweep::Run& r : lhs_runs) {
    log_strata.insert(static_cast<int>((std::log10(std::stod(r.values[0].second)) + 2) / 0.2));
  }
  EXPECT_EQ(log_strata.size(), 10u);
}

TEST(SweepSpecTest, BadSpecsNameTheKey) {
  const std::string dir = testing::ScratchDir("SweepSpec.Bad");
  const auto message = [&](const std::string& body) {
    try {
      WriteSpec(dir, body);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("[vary]\nno-such-option = 1,2\n").find("no-such-option"), std::string::npos);
  EXPECT_NE(message("[vary]\ncf-cutoff = log:0:1:3\n").find("LOW, HIGH > 0"), std::string::npos);
  EXPECT_NE(message("design = lhs\n[vary]\ncf-cutoff = 1,2\n").find("samples"), std::string::npos);
  // Joint smoother keys exist only for the optimised pipeline.
  EXPECT_NE(message("[vary]\nmotion-noise = 1,2\n").find("motion-noise"), std::string::npos);
  EXPECT_EQ(message("pipeline = optimised\n[vary]\nmotion-noise = 1,2\n"), "no error");
}

TEST(SweepRecordTest, RoundTripAndSlices) {
  RunRecord r{"0123456789abcdef", "failed", 1.5, 0.25, "bad\tvalue\nhere", {{"a.b", "1.5"}}};
  const std::string line = FormatRecord(r);
  EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1);
  RunRecord back;
  ASSERT_TRUE(ParseRecord(line.substr(0, line.size() - 1), &back));
  EXPECT_EQ(back.error, "bad value here");
  EXPECT_EQ(back.metrics, r.metrics);
  EXPECT_FALSE(ParseRecord("0123456789ab\tok", &back));  // a record cut by a kill
  EXPECT_EQ(ParseSlice("2/5").index, 2u);
  EXPECT_THROW(ParseSlice("5/5"), Error);
}

constexpr const char* kResumeSpec =
    "design = grid\nmetrics = heading.rms.complementary, truth.*, speed.rmse.*\n"
    "[base]\ncf-mode = first-order\n[vary]\ncf-cutoff = log:0.005:0.2:4\n"
    "vibration-threshold = 0.1,0.3,0.5\n";

// A sweep killed with SIGKILL part-way and resumed gives the results of an uninterrupted one;
// no run is repeated.
TEST(SweepExecuteTest, ResumeAfterKillGivesTheSameResults) {
  const std::string dir = testing::ScratchDir("SweepExecute.Resume");
  const SweepSpec spec = WriteSpec(dir, kResumeSpec);
  const std::string whole = dir + "/whole", killed = dir + "/killed";
  ExecuteOptions options;
  options.jobs = 2;
  options.progress = false;
  const ExecuteSummary s = Execute(spec, whole, options);
  EXPECT_EQ(s.done, 12u);
  EXPECT_EQ(s.failed, 0u);
  EXPECT_EQ(Collect(whole), 0u);

  const std::string part = killed + "/parts/part-0-of-1.tsv";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ExecuteOptions one = options;
    one.jobs = 1;
    Execute(spec, killed, one);
    ::_exit(0);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while ((!fs::exists(part) || Lines(part) < 3) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep finished before it was killed";
  const std::size_t before = Lines(part);
  ASSERT_LT(before, 12u);
  // A record the kill cut short (no newline) is dropped on resume, not parsed.
  std::ofstream(part, std::ios::app) << "0123456789abcdef\tok\t0.1";
  EXPECT_THROW(Execute(spec, killed, options), Error);  // without --resume: refused
  ExecuteOptions resume = options;
  resume.resume = true;
  const ExecuteSummary r = Execute(spec, killed, resume);
  EXPECT_EQ(r.skipped, before);
  EXPECT_EQ(r.done, 12u - before);
  EXPECT_EQ(Lines(part), 12u);
  EXPECT_EQ(Collect(killed), 0u);
  EXPECT_EQ(WithoutTimes(Read(killed + "/results.csv")),
            WithoutTimes(Read(whole + "/results.csv")));
  EXPECT_EQ(Read(killed + "/summary.csv"), Read(whole + "/summary.csv"));
  // Resuming a finished sweep runs nothing.
  EXPECT_EQ(Execute(spec, killed, resume).done, 0u);
}

// One failing configuration is recorded with its error; the others finish. Slices merge into the
// same results as one local run (what the Slurm backend's tasks do).
TEST(SweepExecuteTest, FailingRunIsRecordedAndSlicesMerge) {
  const std::string dir = testing::ScratchDir("SweepExecute.Failing");
  const SweepSpec spec =
      WriteSpec(dir,
                "design = grid\nmetrics = heading.rms.complementary\n[vary]\n"
                "cf-mode = report,no-such-filter,first-order\nvibration-threshold = 0.2,0.4\n");
  ExecuteOptions options;
  options.progress = false;
  const ExecuteSummary s = Execute(spec, dir + "/local", options);
  EXPECT_EQ(s.done, 6u);
  EXPECT_EQ(s.failed, 2u);
  Collect(dir + "/local");
  const std::string results = Read(dir + "/local/results.csv");
  EXPECT_NE(results.find("failed,\"--cf-mode: unknown value 'no-such-filter'"), std::string::npos)
      << results;
  EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 7);
  std::size_t ok = 0;
  for (std::size_t at = 0; (at = results.find(",ok,", at)) != std::string::npos; ++at) ++ok;
  EXPECT_EQ(ok, 4u);

  for (std::size_t i = 0; i < 3; ++i) {
    ExecuteOptions slice = options;
    slice.slice = {i, 3};
    slice.resume = true;
    Execute(spec, dir + "/sliced", slice);
    if (i == 1) {
      EXPECT_EQ(Collect(dir + "/sliced"), 2u);  // slice 2 not yet run: missing
    }
  }
  EXPECT_EQ(Collect(dir + "/sliced"), 0u);
  EXPECT_EQ(WithoutTimes(Read(dir + "/sliced/results.csv")), WithoutTimes(results));
}

// nav sweep takes the loading options of nav optimise / nav compare (one shared definition): they
// reach the loader per role, are kept with the sweep so that a resume cannot mix two ways of
// loading, and are passed on to every Slurm task.
TEST(SweepLoadingTest, LoadingOptionsReachTheLoaderAndArePassedOnToResumesAndSlurmTasks) {
  const std::string dir = testing::ScratchDir("SweepLoading.Options");
  const SweepSpec spec = WriteSpec(
      dir, "design = grid\nmetrics = heading.rms.complementary\n[vary]\ncf-cutoff = 0.05,0.1\n");
  const auto sweep = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"--spec",        spec.path, "--out", dir + "/" + out,
                                     "--no-progress", "--jobs",  "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return cli::RunSweep(args);
  };
  // GIVEN the embedded drive (one recording in each log): a second segment does not exist, and
  // the error names the role's log.
  EXPECT_EQ(sweep("drive_segment", {"--drive-segment", "2"}), 0);
  const std::string drive_segment = Read(dir + "/drive_segment/results.csv");
  EXPECT_NE(drive_segment.find("drive.bag: recording segment 2"), std::string::npos)
      << drive_segment;
  EXPECT_EQ(drive_segment.find(",ok,"), std::string::npos);
  EXPECT_EQ(sweep("calibration_segment", {"--calibration-segment", "2"}), 0);
  EXPECT_NE(Read(dir + "/calibration_segment/results.csv").find("circles.bag: recording segment 2"),
            std::string::npos);
  EXPECT_EQ(sweep("unknown_topic", {"--imu-topic", "/no_such_imu"}), 0);
  EXPECT_NE(Read(dir + "/unknown_topic/results.csv").find("no_such_imu"), std::string::npos);
  // The bag's own topics (given without the '/') and the segment that exists: the default result.
  EXPECT_EQ(sweep("default", {}), 0);
  EXPECT_EQ(sweep("topics", {"--gps-topic", "gps", "--segment", "1"}), 0);
  EXPECT_EQ(WithoutTimes(Read(dir + "/topics/results.csv")),
            WithoutTimes(Read(dir + "/default/results.csv")));
  EXPECT_EQ(Read(dir + "/topics/loading.args"), "--gps-topic\ngps\n--segment\n1\n");
  EXPECT_FALSE(fs::exists(dir + "/default/loading.args"));
  // WHEN resumed with other loading options (or none), THEN refused, naming the recorded ones.
  const std::string other = testing::ErrorOf([&] {
    sweep("topics", {"--gps-topic", "gps", "--resume"});
  });
  EXPECT_NE(other.find("loading.args"), std::string::npos) << other;
  EXPECT_NE(other.find("--segment"), std::string::npos) << other;
  EXPECT_NE(testing::ErrorOf([&] {
              sweep("default", {"--segment", "1", "--resume"});
            }).find("with other options (none)"),
            std::string::npos);
  EXPECT_EQ(sweep("topics", {"--gps-topic", "gps", "--segment", "1", "--resume"}), 0);

  // AND a Slurm task is given the same options (sbatch replaced by a script that prints a job id).
  const std::string bin = dir + "/bin";
  fs::create_directories(bin);
  std::ofstream(bin + "/sbatch") << "#!/bin/sh\necho 4242\n";
  fs::permissions(bin + "/sbatch", fs::perms::owner_all);
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", (bin + ":" + path).c_str(), 1);
  const int submitted = sweep("slurm", {"--backend", "slurm", "--msg-path", "a b", "--msg-path",
                                        "it's", "--min-imu-rate", "0.5"});
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(submitted, 0);
  const std::string script = Read(dir + "/slurm/slurm/sweep.sbatch");
  EXPECT_NE(script.find("--no-progress '--msg-path' 'a b' '--msg-path' 'it'\\''s' "
                        "'--min-imu-rate' '0.5'\n"),
            std::string::npos)
      << script;
  EXPECT_EQ(Read(dir + "/slurm/loading.args"),
            "--msg-path\na b\n--msg-path\nit's\n--min-imu-rate\n0.5\n");
}

}  // namespace
}  // namespace nav::sweep
