#include "nav/core/time.h"

namespace nav {

std::vector<double> RelativeSeconds(const std::vector<TimeNs>& times_ns, TimeNs t0_ns) {
  std::vector<double> seconds(times_ns.size());
  for (std::size_t i = 0; i < times_ns.size(); ++i)
    seconds[i] = NanosToSeconds(times_ns[i] - t0_ns);
  return seconds;
}

}  // namespace nav
