// The simulator's ground truth (nav/sim/simulator.h) as the metrics' minimal Truth, and the errors
// of the closed-form constants against the simulated ones.
#pragma once

#include <vector>

#include "nav/closed_form/pipeline.h"
#include "nav/metrics/metrics.h"
#include "nav/sim/simulator.h"

namespace nav::metrics {

// Times relative to t0_ns (the estimate's origin); positions shifted into the estimate's GPS frame
// by gps_offset_enu_m (ENU of the estimate's first GPS fix in the simulator's frame: pass the
// true position minus error of that fix, or its measured position for a GPS-frame comparison).
Truth TruthFromSimulation(const sim::Truth& truth, TimeNs t0_ns,
                          const Eigen::Vector2d& gps_offset_enu_m);

// Closed-form constants against the simulated ones: soft-iron axis ratio sigma (the singular-value
// ratio of the soft-iron matrix' horizontal block), hard iron x/y [T], x_c [m] (mean and least
// squares), mean pitch against the mounting pitch [rad].
std::vector<ConstantError> ClosedFormConstantErrors(const closed_form::ClosedFormResult& result,
                                                    const sim::Truth& truth);

}  // namespace nav::metrics
