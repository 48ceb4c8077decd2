// Two independent pieces of work on up to two threads: the closed-form pipeline's way of using a
// second core. Each piece writes only its own outputs, so the results do not depend on the
// thread count (bit-identical to running them one after the other).
#pragma once

#include <exception>
#include <system_error>
#include <thread>
#include <utility>

namespace nav::closed_form {

// The thread count a ClosedFormOptions::threads of 0 means: the hardware's, capped at 2 (the
// pipeline has at most two independent lanes).
int DefaultPipelineThreads();

// CPU time of the calling thread [s] (CLOCK_THREAD_CPUTIME_ID).
double ThreadCpuSeconds();

// CPU time each lane of one RunTwoLanes took, on whichever thread ran it [s].
struct LaneCpu {
  double first_s = 0.0, second_s = 0.0;
  bool second_on_worker = false;  // second() ran on the second thread
};

// Runs first() and second(); on a second thread when threads >= 2 (first() on the caller's),
// else one after the other. Exceptions are rethrown after both finished, first()'s before
// second()'s (the order of the one-thread run). Falls back to one thread when no thread can be
// started. `cpu`, when not null, receives each lane's CPU time.
template <typename First, typename Second>
void RunTwoLanes(int threads, First&& first, Second&& second, LaneCpu* cpu = nullptr) {
  auto timed = [cpu](auto& lane, double LaneCpu::*slot) {
    if (cpu == nullptr) return lane();
    const double start = ThreadCpuSeconds();
    lane();
    cpu->*slot = ThreadCpuSeconds() - start;
  };
  if (threads < 2) {
    timed(first, &LaneCpu::first_s);
    timed(second, &LaneCpu::second_s);
    return;
  }
  std::exception_ptr second_error;
  std::thread worker;
  try {
    worker = std::thread([&] {
      try {
        timed(second, &LaneCpu::second_s);
      } catch (...) {
        second_error = std::current_exception();
      }
    });
  } catch (const std::system_error&) {  // no thread available: run in order
    timed(first, &LaneCpu::first_s);
    timed(second, &LaneCpu::second_s);
    return;
  }
  if (cpu != nullptr) cpu->second_on_worker = true;
  std::exception_ptr first_error;
  try {
    timed(first, &LaneCpu::first_s);
  } catch (...) {
    first_error = std::current_exception();
  }
  worker.join();
  if (first_error) std::rethrow_exception(first_error);
  if (second_error) std::rethrow_exception(second_error);
}

}  // namespace nav::closed_form
