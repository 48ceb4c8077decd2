// The registry of subcommands. Each lives in cmd_<name>.cc.
#include "commands.h"
#include "command.h"

namespace nav::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"inspect", "what a log holds: streams, types, counts, rates, clocks, units, warnings",
       RunInspect},
      {"closed-form",
       "the report's closed-form pipeline: calibration, yaw, speed, dead reckoning, x_c, metrics",
       RunClosedForm},
      {"simulate",
       "a drive with ground truth: route, IMU, magnetometer, GPS, written in any format",
       RunSimulate},
      {"optimise",
       "the Ceres problems on a circles recording and a drive: magnetometer calibration, yaw, "
       "speed and bias, lever arm, joint smoother",
       RunOptimise},
      {"compare",
       "closed-form against optimised on the same circles and drive, side by side on every "
       "metric (and against the simulator's truth with --truth)",
       RunCompare},
      {"run",
       "the whole analysis: closed form, optimisation, comparison, exports, figures, report.html "
       "(no inputs: the embedded default data)",
       RunRun},
      {"sweep",
       "parameter sensitivity studies over drives, locally in parallel or as a Slurm job array",
       RunSweep},
  };
  return commands;
}

}  // namespace nav::cli
