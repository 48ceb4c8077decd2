// The subcommands' entry points, one per cmd_<name>.cc, listed by Commands() (commands.cc). Each
// takes the arguments after the subcommand's name and returns the process' exit status.
#pragma once

#include <string>
#include <vector>

namespace nav::cli {

int RunInspect(const std::vector<std::string>& args);     // cmd_inspect.cc
int RunClosedForm(const std::vector<std::string>& args);  // cmd_closed_form.cc
int RunSimulate(const std::vector<std::string>& args);    // cmd_simulate.cc
int RunOptimise(const std::vector<std::string>& args);    // cmd_optimise.cc
int RunCompare(const std::vector<std::string>& args);     // cmd_compare.cc
int RunSweep(const std::vector<std::string>& args);       // cmd_sweep.cc
int RunRun(const std::vector<std::string>& args);         // cmd_run.cc

}  // namespace nav::cli
