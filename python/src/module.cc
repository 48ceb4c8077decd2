// nav._nav: the compiled part of the Python package `nav` (docs/python.md). Each function takes
// the argument list the command line would get (the package turns keyword arguments into
// "--name value"), parses it with the command's own option definitions, runs the command's code
// with the GIL released, and returns dicts of numpy arrays (convert.h). po::error (a bad option)
// becomes ValueError, nav::Error (a bad file, an unusable input) nav.Error, both with the
// command line's message. Progress lines go to `emit(level, text)` (the package forwards them to
// the `logging` logger "nav" or to the caller's callback); Ctrl-C stops a Ceres solve at its next
// iteration with KeyboardInterrupt.
#include <memory>
#include <ostream>
#include <streambuf>
#include <string>
#include <vector>

#include <ceres/iteration_callback.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "command.h"
#include "command_api.h"
#include "convert.h"
#include "nav/core/error.h"
#include "nav/metrics/closed_form_output.h"
#include "nav/sim/truth_io.h"
#include "run_internal.h"
#include "run_pipeline.h"

namespace nav::python {
namespace {

namespace po = boost::program_options;

constexpr int kDebug = 10;  // logging.DEBUG
constexpr int kInfo = 20;   // logging.INFO

// Calls emit(level, line) under the GIL; an exception of the callback is reported as unraisable
// (a progress callback cannot stop a solve by failing), but a KeyboardInterrupt (Ctrl-C whose
// handler ran inside the callback) is scheduled again, for the next Ceres iteration's check.
void Emit(const py::object& emit, int level, const std::string& line) {
  py::gil_scoped_acquire gil;
  try {
    emit(level, line);
  } catch (py::error_already_set& error) {
    if (error.matches(PyExc_KeyboardInterrupt)) {
      PyErr_SetInterrupt();
    } else {
      error.discard_as_unraisable("nav progress callback");
    }
  }
}

// An ostream buffer that hands every complete line to `emit` at INFO.
class LineSink : public std::streambuf {
 public:
  explicit LineSink(py::object emit) : emit_(std::move(emit)) {}
  ~LineSink() override {
    if (!line_.empty()) Emit(emit_, kInfo, line_);
  }

 protected:
  int overflow(int c) override {
    if (c == traits_type::eof()) return 0;
    if (c == '\n') {
      Emit(emit_, kInfo, line_);
      line_.clear();
    } else {
      line_.push_back(static_cast<char>(c));
    }
    return c;
  }

 private:
  py::object emit_;
  std::string line_;
};

// After every Ceres iteration: delivers pending signals (SIGINT: KeyboardInterrupt, thrown through
// the solve; only in the main thread, where Python runs its handlers) and reports the iteration at
// DEBUG.
class SignalCheck : public ceres::IterationCallback {
 public:
  explicit SignalCheck(py::object emit) : emit_(std::move(emit)) {}
  ~SignalCheck() override {
    py::gil_scoped_acquire gil;
    emit_ = py::object();
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    try {
      emit_(kDebug, "Ceres iteration " + std::to_string(summary.iteration) + ": cost " +
                        std::to_string(summary.cost));
    } catch (py::error_already_set& error) {
      if (error.matches(PyExc_KeyboardInterrupt)) throw;
      error.discard_as_unraisable("nav progress callback");
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  py::object emit_;
};

// The solver settings' iteration callback for one call; held by the settings that the call's
// command owns, released under the GIL (SignalCheck's destructor).
std::shared_ptr<ceres::IterationCallback> Interruptible(const py::object& emit) {
  return std::make_shared<SignalCheck>(emit);
}

void RequireParsed(bool parsed, const std::string& command) {
  // --help prints the command's help and asks for nothing to be done.
  if (!parsed) throw py::value_error("--help given: nav " + command + "'s options were printed");
}

py::dict Load(const std::vector<std::string>& args) {
  LoadOptions load;
  std::string mounting;
  std::vector<std::string> files;
  po::options_description options("Loading");
  options.add_options()("file", po::value<std::vector<std::string>>(&files)->composing(),
                        "log files or rosbag2 folders");
  options.add(cli::LoadOptionsDescription(load, mounting));
  po::positional_options_description positional;
  positional.add("file", -1);
  po::variables_map values;
  RequireParsed(
      cli::ParseCommandLine("inspect", "FILE... [options]", args, options, positional, values),
      "inspect");
  cli::FinishLoadOptions(mounting, load);
  if (files.empty()) throw Error("no log given");
  Drive drive;
  std::string info;
  {
    py::gil_scoped_release release;
    const LogContents contents = ReadLogs(files, load);
    drive = AssembleDrive(contents, load);
    info = cli::InspectJson(contents, drive);
  }
  py::dict skipped;
  for (const auto& [kind, count] : drive.metadata.skipped.counts()) skipped[py::str(kind)] = count;
  py::dict object;
  object["imu"] = ImuColumns(drive);
  object["gps"] = GpsColumns(drive);
  object["warnings"] = WarningList(drive.metadata.warnings);
  object["skipped"] = skipped;
  object["info"] = info;
  object["files"] = files;
  return object;
}

py::dict ReadTruth(const std::string& path) { return TruthObject(sim::ReadTruthCsv(path)); }

int RunCommand(const std::string& name, const std::vector<std::string>& args) {
  for (const cli::Command& command : cli::Commands()) {
    if (name != command.name) continue;
    py::gil_scoped_release release;
    return command.run(args);
  }
  throw py::value_error("unknown command '" + name + "'");
}

py::dict ClosedForm(const std::vector<std::string>& args, const py::object& emit) {
  cli::ClosedFormCommand command;
  RequireParsed(cli::ParseClosedFormCommand(args, &command), "closed-form");
  cli::ClosedFormOutputs outputs;
  LineSink sink(emit);  // holds `emit`: made and destroyed under the GIL
  std::ostream log(&sink);
  {
    py::gil_scoped_release release;
    outputs = cli::SolveClosedForm(command, log);
    if (!command.inputs.out_dir.empty()) {
      metrics::WriteClosedFormFiles(outputs.result, outputs.metrics, command.inputs.out_dir);
    }
  }
  return ClosedFormObject(std::move(outputs));
}

py::dict Optimise(const std::vector<std::string>& args, const py::object& emit) {
  cli::OptimiseCommand command;
  RequireParsed(cli::ParseOptimiseCommand(args, &command), "optimise");
  command.settings.solver.iteration_callback = Interruptible(emit);
  pipeline::OptimiseResult result;
  LineSink sink(emit);  // holds `emit`: made and destroyed under the GIL
  std::ostream log(&sink);
  {
    py::gil_scoped_release release;
    result = cli::SolveOptimise(command, log);
    if (!command.inputs.out_dir.empty()) {
      cli::WriteOptimiseFiles(command.inputs.out_dir, result, log);
    }
  }
  return OptimiseObject(std::move(result));
}

py::dict Compare(const std::vector<std::string>& args, const py::object& emit) {
  cli::CompareCommand command;
  RequireParsed(cli::ParseCompareCommand(args, &command), "compare");
  command.settings.solver.iteration_callback = Interruptible(emit);
  cli::CompareOutputs outputs;
  metrics::MetricsTable closed_metrics;
  LineSink sink(emit);  // holds `emit`: made and destroyed under the GIL
  std::ostream log(&sink);
  {
    py::gil_scoped_release release;
    outputs = cli::SolveCompare(command, log);
    if (!command.inputs.out_dir.empty()) {
      cli::WriteCompareFiles(command.inputs.out_dir, outputs.table, command.markdown);
    }
    closed_metrics = metrics::EvaluateClosedForm(outputs.closed_form, command.compare.metrics);
  }
  py::dict object;
  object["comparison"] = ComparisonColumns(outputs.table);
  object["comparison_text"] = outputs.table.ToText();
  object["closed_form"] =
      ClosedFormObject({std::move(outputs.closed_form), std::move(closed_metrics)});
  object["optimised"] = OptimiseObject(std::move(outputs.optimised));
  return object;
}

py::dict Run(const std::vector<std::string>& args, const py::object& emit) {
  cli::RunOptions options;
  RequireParsed(cli::ParseRunCommand(args, &options), "run");
  options.optimise.solver.iteration_callback = Interruptible(emit);
  cli::run::RunData data;
  LineSink sink(emit);  // holds `emit`: made and destroyed under the GIL
  std::ostream log(&sink);
  {
    py::gil_scoped_release release;
    cli::RunPipeline(options, log, &data);
  }
  return RunObject(std::move(data));
}

}  // namespace
}  // namespace nav::python

PYBIND11_MODULE(_nav, m) {
  namespace py = pybind11;
  using namespace nav::python;
  m.doc() = "nav's commands as functions over argument lists (use the package `nav`)";
  static py::exception<nav::Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const boost::program_options::error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const nav::Error& e) {
      error(e.what());
    }
  });
  m.def("load", &Load, py::arg("args"), "nav.load: a Drive's columns, warnings, inspect JSON");
  m.def("read_truth", &ReadTruth, py::arg("path"), "the simulator's NAME.truth.csv");
  m.def("run_command", &RunCommand, py::arg("name"), py::arg("args"),
        "runs `nav NAME ARGS...` (its files, its printout on stdout); returns its exit code");
  m.def("closed_form", &ClosedForm, py::arg("args"), py::arg("emit"));
  m.def("optimise", &Optimise, py::arg("args"), py::arg("emit"));
  m.def("compare", &Compare, py::arg("args"), py::arg("emit"));
  m.def("run", &Run, py::arg("args"), py::arg("emit"));
  m.attr("version") = NAV_VERSION_STRING;
}
