// nav: factor-graph smoothing for car navigation with a low-cost IMU and 1 Hz GPS.
//   nav <command> [options]      nav <command> --help      nav --help
#include <iostream>
#include <string>
#include <vector>

#include "command.h"
#include "nav/core/error.h"
#include "nav/solvers/solver_settings.h"

namespace {

void PrintHelp() {
  std::cout << "nav " << NAV_VERSION_STRING
            << ": factor-graph smoothing for car navigation with a low-cost IMU and GPS\n\n"
               "Usage: nav <command> [options]   (nav <command> --help for its options)\n\n"
               "Commands:\n";
  for (const nav::cli::Command& command : nav::cli::Commands()) {
    std::cout << "  " << command.name << std::string(14 - std::string(command.name).size(), ' ')
              << command.summary << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  nav::solvers::KeepLargeBuffersInTheHeap();  // before any allocation of a solve
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintHelp();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  if (name == "--version") {
    std::cout << "nav " << NAV_VERSION_STRING << "\n";
    return 0;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const nav::cli::Command& command : nav::cli::Commands()) {
    if (name != command.name) continue;
    try {
      return command.run(args);
    } catch (const boost::program_options::error& error) {
      std::cerr << "nav " << name << ": " << error.what() << " (see nav " << name << " --help)\n";
      return 2;
    } catch (const nav::Error& error) {
      std::cerr << "nav " << name << ": error: " << error.what() << "\n";
      return 1;
    } catch (const std::exception& error) {
      std::cerr << "nav " << name << ": internal error: " << error.what() << "\n";
      return 1;
    }
  }
  std::cerr << "nav: unknown command '" << name << "' (see nav --help)\n";
  return 2;
}
