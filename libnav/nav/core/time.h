// Time in nav: int64 nanoseconds since the Unix epoch in the data model;
// seconds as double only inside computations.
#pragma once

#include <cstdint>
#include <vector>

namespace nav {

using TimeNs = std::int64_t;

constexpr TimeNs kNanosPerSecond = 1'000'000'000;

inline double NanosToSeconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

inline TimeNs SecondsToNanos(double t_s) {
  return static_cast<TimeNs>(t_s * 1e9 + (t_s >= 0 ? 0.5 : -0.5));
}

// ROS-style split stamp (secs, nsecs) to nanoseconds.
inline TimeNs StampToNanos(std::int64_t secs, std::int64_t nsecs) {
  return secs * kNanosPerSecond + nsecs;
}

// Seconds relative to `t0_ns`: the representation every computation uses.
std::vector<double> RelativeSeconds(const std::vector<TimeNs>& times_ns, TimeNs t0_ns);

}  // namespace nav
