// Parameter sweeps (docs/sweep.md): a spec file names drives, base parameters and parameters to
// vary; the runs it generates are evaluated with the closed-form pipeline or the joint smoother,
// each run's metrics appended to a result file (one line per run, fsync'ed), and the result files
// of any number of slices merged into results.csv and a sensitivity summary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/io/assembly/load.h"

namespace nav::sweep {

using KeyValues = std::vector<std::pair<std::string, std::string>>;

struct DriveSpec {
  std::string name;
  std::vector<std::string> calibration;  // circles recording files
  std::vector<std::string> logs;         // driving recording files
  std::string truth_csv;                 // simulator truth.csv (empty: a real drive)
  std::string truth_gps_csv;             // simulator truth_gps.csv
};

// One varied parameter: its values for grid / one-at-a-time designs and its range for Latin
// hypercube samples.
//   lin:LO:HI:N   N values LO..HI evenly spaced
//   log:LO:HI:N   N values LO..HI evenly spaced in log (LO, HI > 0)
//   list:A,B,C    or A,B,C: the given values (strings: numbers, names)
struct ParameterSpec {
  std::string key;
  std::string kind;                 // "lin", "log" or "list"
  std::vector<std::string> values;  // as passed to the pipeline
  double low = 0.0, high = 0.0;     // lin, log
  std::string base;                 // [base] value, else the middle value
};

enum class Design { kGrid, kOneAtATime, kLatinHypercube };

enum class Pipeline { kClosedForm, kOptimised };

struct SweepSpec {
  std::string path;  // spec file (relative paths in it are relative to its folder)
  std::string text;  // its bytes: the copy kept in the output folder
  Pipeline pipeline = Pipeline::kClosedForm;
  Design design = Design::kGrid;
  std::size_t samples = 0;  // Latin hypercube sample count
  std::uint64_t seed = 1;
  std::vector<DriveSpec> drives;
  KeyValues base;
  std::vector<ParameterSpec> vary;
  std::vector<std::string> metrics;  // names or prefixes ending in '*'; empty: all
};

// True when `key` is a parameter the pipeline takes: a nav closed-form option, a joint smoother
// option (optimised; docs/sweep.md lists them) or a GPS study key (gps-decimate, gps-noise,
// gps-outage).
bool IsKnownParameter(const std::string& key, Pipeline pipeline);

// Parses a spec (Boost.Program_options config syntax, docs/sweep.md). Throws nav::Error naming
// the file and the bad key or value.
SweepSpec ParseSpecText(const std::string& text, const std::string& path);
SweepSpec ReadSpec(const std::string& path);

struct Run {
  std::size_t index = 0;  // position in the spec's run order
  std::string id;         // 16 hex digits: hash of pipeline, drive, base and varied values
  std::size_t drive = 0;
  KeyValues values;  // every varied key, in spec order
};
std::vector<Run> GenerateRuns(const SweepSpec& spec);

struct RunRecord {
  std::string id;
  std::string status;  // "ok", "failed"
  double wall_s = 0.0;
  double solver_s = 0.0;
  std::string error;
  KeyValues metrics;  // name, formatted value
};
// One line: id TAB status TAB wall_s TAB solver_s TAB error TAB name=value ... LF (tabs and
// newlines in the error replaced by spaces).
std::string FormatRecord(const RunRecord& record);
bool ParseRecord(const std::string& line, RunRecord* record);

// How the drives' logs are loaded: nav sweep's loading options (those of nav optimise and
// nav compare: --mounting, --segment, --calibration-segment / --drive-segment, --imu-topic, ...).
struct LoadingOptions {
  LoadOptions calibration;  // the circles recordings'
  LoadOptions drive;        // the driving recordings'
  // The options as given ("--imu-topic", "/imu", ...): kept in out_dir/loading.args so that a
  // resumed sweep or a Slurm task loads the logs the same way.
  std::vector<std::string> args;
};

// Evaluates runs; loads and preprocesses each drive once (shared by every run and thread).
class Evaluator {
 public:
  explicit Evaluator(const SweepSpec& spec, const LoadingOptions& loading = {});
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;
  // Never throws: a failing run gives status "failed" and the error. `buffer` is the caller's
  // (one per thread), reused across runs.
  RunRecord Evaluate(const Run& run, closed_form::ClosedFormResult* buffer) const;

 private:
  struct Shared;
  std::unique_ptr<Shared> shared_;
};

struct Slice {
  std::size_t index = 0;
  std::size_t count = 1;
};
// "i/n" with 0 <= i < n; throws nav::Error otherwise.
Slice ParseSlice(const std::string& text);

struct ExecuteOptions {
  int jobs = 0;  // 0: every core
  bool resume = false;
  Slice slice;
  bool progress = true;
  LoadingOptions loading;
};
struct ExecuteSummary {
  std::size_t total = 0;    // runs in the slice
  std::size_t skipped = 0;  // already finished (resume)
  std::size_t done = 0;     // finished now
  std::size_t failed = 0;   // of those
  bool interrupted = false;
};
// Runs the slice into out_dir/parts/part-<i>-of-<n>.tsv (appending, fsync per record) after
// writing out_dir/sweep.spec (and out_dir/loading.args when loading options were given; a folder
// whose sweep was loaded with other options is an error). Without resume, a folder already
// holding results is an error.
// SIGINT / SIGTERM stop it after the runs in progress (their records are kept).
ExecuteSummary Execute(const SweepSpec& spec, const std::string& out_dir,
                       const ExecuteOptions& options);

// Merges every part file of out_dir into out_dir/results.csv (one row per run in spec order:
// run, id, drive, status, error, wall_s, solver_s, p.<key>..., m.<metric>...) and
// out_dir/summary.csv (metric, parameter, method, effect, rank). Returns the number of runs
// without a result (rows with status "missing").
std::size_t Collect(const std::string& out_dir);

// Slurm: writes out_dir/slurm/sweep.sbatch (an array of `tasks` tasks, each running
// `nav sweep --spec SPEC --out DIR --slice i/tasks --jobs 1`) and submits it with sbatch
// (`--wait` when wait is set, then collects). Returns the sbatch output (the job id).
struct SlurmOptions {
  std::size_t tasks = 0;  // 0: min(runs, 64)
  std::string nav_binary;
  std::string sbatch_args;  // extra arguments, e.g. "--partition=debug"
  bool wait = false;
  std::vector<std::string> loading_args;  // LoadingOptions::args, passed on to every task
};
std::string SubmitSlurm(const SweepSpec& spec, const std::string& out_dir,
                        const SlurmOptions& options);

}  // namespace nav::sweep
