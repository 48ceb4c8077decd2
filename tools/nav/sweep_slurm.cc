// Sweep execution on Slurm: one array job whose tasks each run a slice of the sweep into its
// part file (docs/sweep.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "nav/core/error.h"
#include "sweep.h"
#include "sweep_records.h"

namespace nav::sweep {
namespace {

namespace fs = std::filesystem;

// `text` in single quotes for sh ('\'' for a quote inside).
std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace

std::string SubmitSlurm(const SweepSpec& spec, const std::string& out_dir,
                        const SlurmOptions& options) {
  const std::size_t runs = GenerateRuns(spec).size();
  const std::size_t tasks =
      std::max<std::size_t>(1, options.tasks > 0 ? options.tasks : std::min<std::size_t>(runs, 64));
  const fs::path out = fs::absolute(out_dir);
  fs::create_directories(out / "slurm");
  fs::create_directories(out / "parts");
  const std::string spec_copy = (out / "sweep.spec").string();
  const bool existing = fs::exists(spec_copy);
  if (existing && ReadFile(spec_copy) != spec.text) {
    throw FileError(spec_copy, "the folder holds another sweep: use a new --out");
  }
  RecordLoadingArgs(out.string(), options.loading_args, existing);
  WriteAtomically(spec_copy, spec.text);
  std::string loading;
  for (const std::string& arg : options.loading_args) loading += " " + ShellQuoted(arg);
  const std::string spec_path = fs::absolute(spec.path).string();
  std::ostringstream script;
  script << "#!/bin/sh\n"
         << "#SBATCH --job-name=nav-sweep\n"
         << "#SBATCH --array=0-" << tasks - 1 << "\n"
         << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n"
         << "#SBATCH --output=" << (out / "slurm" / "task-%a.log").string() << "\n"
         << "# Each task runs its slice of the sweep into parts/part-<i>-of-" << tasks
         << ".tsv; --resume makes a requeued task skip the runs it already finished.\n"
         << "exec '" << options.nav_binary << "' sweep --spec '" << spec_path << "' --out '"
         << out.string() << "' --slice \"${SLURM_ARRAY_TASK_ID}/" << tasks
         << "\" --jobs 1 --resume --no-progress" << loading << "\n";
  const std::string script_path = (out / "slurm" / "sweep.sbatch").string();
  WriteAtomically(script_path, script.str());
  const std::string command = "sbatch --parsable " + std::string(options.wait ? "--wait " : "") +
                              options.sbatch_args + " '" + script_path + "' 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) throw Error("cannot run sbatch");
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  const int status = ::pclose(pipe);
  if (status != 0) throw Error("sbatch failed (" + command + "): " + output);
  return output;
}

}  // namespace nav::sweep
