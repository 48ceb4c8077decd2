// Sweep execution on this machine: a slice's runs on a pool of worker threads, each record
// appended to the slice's part file and fsync'ed, stopped between runs by SIGINT/SIGTERM
// (docs/sweep.md).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "nav/core/error.h"
#include "sweep.h"
#include "sweep_records.h"

namespace nav::sweep {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Set by SIGINT/SIGTERM while a sweep runs (a signal handler can only touch such a flag).
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void OnStopSignal(int) { g_stop_signal = 1; }

void PrintProgress(std::size_t done, std::size_t failed, std::size_t total, double elapsed_s,
                   bool final) {
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const double remaining = rate > 0 ? (total - done) / rate : NAN;
  char line[160];
  std::snprintf(line, sizeof(line), "\r%zu/%zu runs done, %zu failed, %.1f runs/s, %s remaining   ",
                done, total, failed, rate,
                std::isfinite(remaining)
                    ? (std::to_string(static_cast<long>(std::ceil(remaining))) + " s").c_str()
                    : "? s");
  std::cerr << line << (final ? "\n" : "") << std::flush;
}

}  // namespace

ExecuteSummary Execute(const SweepSpec& spec, const std::string& out_dir,
                       const ExecuteOptions& options) {
  fs::create_directories(fs::path(out_dir) / "parts");
  const std::string spec_copy = (fs::path(out_dir) / "sweep.spec").string();
  std::map<std::string, RunRecord> finished = ReadRecords(out_dir);
  const bool existing = fs::exists(spec_copy);
  if (existing) {
    if (ReadFile(spec_copy) != spec.text) {
      throw FileError(spec_copy, "the folder holds another sweep (its spec differs from " +
                                     spec.path + "): use a new --out");
    }
  }
  RecordLoadingArgs(out_dir, options.loading.args, existing);
  if (!existing) WriteAtomically(spec_copy, spec.text);
  if (!options.resume && !finished.empty()) {
    throw Error(out_dir + " already holds " + std::to_string(finished.size()) +
                " finished runs: continue with --resume or use a new --out");
  }
  ExecuteSummary summary;
  std::vector<Run> todo;
  for (Run& run : GenerateRuns(spec)) {
    if (run.index % options.slice.count != options.slice.index) continue;
    ++summary.total;
    if (finished.count(run.id)) {
      ++summary.skipped;
    } else {
      todo.push_back(std::move(run));
    }
  }
  if (todo.empty()) return summary;

  // Ctrl-C / SIGTERM from here on (loading included) stop the sweep between runs.
  g_stop_signal = 0;
  struct sigaction action = {}, old_int = {}, old_term = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, &old_int);
  ::sigaction(SIGTERM, &action, &old_term);
  const Evaluator evaluator(spec, options.loading);
  const std::string part = PartPath(out_dir, options.slice);
  const int fd = OpenPart(part);

  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::string write_error;
  const auto start = Clock::now();
  const auto worker = [&] {
    closed_form::ClosedFormResult buffer;  // reused by this worker's runs
    while (!g_stop_signal) {
      const std::size_t i = next++;
      if (i >= todo.size()) return;
      const RunRecord record = evaluator.Evaluate(todo[i], &buffer);
      const std::string line = FormatRecord(record);
      const std::lock_guard<std::mutex> lock(mutex);
      // One write of the whole line, then fsync: a record is either complete or cut (ignored).
      if (::write(fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()) ||
          ::fsync(fd) != 0) {
        write_error = "cannot append to " + part;
        g_stop_signal = 1;
        return;
      }
      ++summary.done;
      if (record.status != "ok") ++summary.failed;
    }
  };
  const int jobs = options.jobs > 0
                       ? options.jobs
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(todo.size())); ++t) {
    threads.emplace_back(worker);
  }
  std::atomic<bool> finished_all{false};
  std::thread progress([&] {
    while (!finished_all && options.progress) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      const std::lock_guard<std::mutex> lock(mutex);
      PrintProgress(summary.done, summary.failed, todo.size(),
                    std::chrono::duration<double>(Clock::now() - start).count(), false);
    }
  });
  for (std::thread& t : threads) t.join();
  finished_all = true;
  progress.join();
  if (options.progress) {
    PrintProgress(summary.done, summary.failed, todo.size(),
                  std::chrono::duration<double>(Clock::now() - start).count(), true);
  }
  ::close(fd);
  summary.interrupted = g_stop_signal && summary.done < todo.size();
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);
  if (!write_error.empty()) throw Error(write_error);
  return summary;
}

}  // namespace nav::sweep
