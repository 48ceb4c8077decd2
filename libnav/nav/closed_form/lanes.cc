#include "nav/closed_form/lanes.h"

#include <time.h>

#include <algorithm>

namespace nav::closed_form {

int DefaultPipelineThreads() {
  const unsigned hardware = std::thread::hardware_concurrency();  // 0: unknown
  return static_cast<int>(std::clamp(hardware, 1u, 2u));
}

double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

}  // namespace nav::closed_form
