// `nav sweep`: parameter sensitivity studies (docs/sweep.md), locally on every core or as a
// Slurm job array; --collect merges the per-slice result files.
#include <iostream>
#include <string>
#include <vector>

#include <unistd.h>

#include "command.h"
#include "nav/core/error.h"
#include "sweep.h"

namespace nav::cli {

namespace {

std::string SelfPath() {
  char path[4096];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (n <= 0) throw Error("cannot find the nav executable (/proc/self/exe)");
  return std::string(path, static_cast<std::size_t>(n));
}

void PrintCollected(const std::string& out, std::size_t missing) {
  std::cout << "wrote " << out << "/results.csv and " << out << "/summary.csv";
  if (missing > 0) std::cout << " (" << missing << " runs have no result yet: status missing)";
  std::cout << "\n";
}

}  // namespace

int RunSweep(const std::vector<std::string>& args) {
  std::string spec_path, out, backend = "local", slice_text, collect, sbatch_args;
  sweep::ExecuteOptions options;
  sweep::SlurmOptions slurm;
  bool no_progress = false;
  po::options_description d("Sweep");
  d.add_options()("spec", po::value(&spec_path), "sweep spec file (docs/sweep.md)")(
      "out", po::value(&out), "output folder (sweep.spec, parts/, results.csv, summary.csv)")(
      "backend", po::value(&backend)->default_value(backend),
      "local (threads on this machine) or slurm (sbatch --array)")(
      "jobs", po::value(&options.jobs)->default_value(0),
      "parallel runs, each single-threaded (0: every core)")(
      "resume", po::bool_switch(&options.resume), "continue an interrupted sweep in --out")(
      "slice", po::value(&slice_text), "run only slice I/N (runs with index % N == I)")(
      "collect", po::value(&collect), "merge the result files of the sweep in this folder")(
      "no-progress", po::bool_switch(&no_progress), "no progress line")(
      "tasks", po::value(&slurm.tasks)->default_value(0), "slurm: array tasks (0: min(runs, 64))")(
      "sbatch-args", po::value(&sbatch_args), "slurm: extra sbatch arguments")(
      "wait", po::bool_switch(&slurm.wait), "slurm: wait for the array, then collect");
  LoadOptions load;
  std::string mounting;
  RoleSegments segments;
  po::options_description loading = LoadOptionsDescription(load, mounting);
  loading.add(RoleSegmentsDescription(segments));
  d.add(loading);
  po::variables_map values;
  if (!ParseCommandLine("sweep", "--spec SWEEP_FILE --out DIR | --collect DIR", args, d,
                        po::positional_options_description(), values)) {
    return 0;
  }
  FinishLoadOptions(mounting, load);
  options.loading = {WithSegment(load, segments.calibration), WithSegment(load, segments.drive),
                     SetOptionsAsArguments(values, loading)};
  slurm.loading_args = options.loading.args;
  if (!collect.empty()) {
    PrintCollected(collect, sweep::Collect(collect));
    return 0;
  }
  if (spec_path.empty() || out.empty()) throw Error("nav sweep needs --spec and --out");
  const sweep::SweepSpec spec = sweep::ReadSpec(spec_path);
  if (backend == "slurm") {
    slurm.nav_binary = SelfPath();
    slurm.sbatch_args = sbatch_args;
    std::cout << "submitted: " << sweep::SubmitSlurm(spec, out, slurm);
    if (slurm.wait) {
      PrintCollected(out, sweep::Collect(out));
    } else {
      std::cout << "merge when the array is done: nav sweep --collect " << out << "\n";
    }
    return 0;
  }
  if (backend != "local") throw Error("--backend: expected local or slurm, got '" + backend + "'");
  if (!slice_text.empty()) options.slice = sweep::ParseSlice(slice_text);
  options.progress = !no_progress;
  const sweep::ExecuteSummary s = sweep::Execute(spec, out, options);
  std::cout << s.total << " runs in the slice: " << s.skipped << " already done, " << s.done
            << " run now (" << s.failed << " failed)\n";
  if (s.interrupted) {
    std::cout << "interrupted: continue with nav sweep --spec " << spec_path << " --out " << out
              << " --resume\n";
    return 130;
  }
  if (options.slice.count == 1) PrintCollected(out, sweep::Collect(out));
  return 0;
}

}  // namespace nav::cli
