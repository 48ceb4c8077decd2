// Results of nav's commands as Python objects for the pure-Python package (python/nav): every
// series a dict of column name -> numpy array over a buffer the module owns (a moved or built
// std::vector kept alive by a capsule, so the arrays are not copied again: pandas builds its
// DataFrames over them), every table of strings a dict of lists. The column names are those of
// the command line's files, so a result compares with what `nav <command> --out` writes.
#pragma once

#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "command_api.h"
#include "nav/core/drive.h"
#include "nav/sim/simulator.h"
#include "run_internal.h"

namespace nav::python {

namespace py = pybind11;

// A float64 array owning `values` (moved, not copied).
py::array OwnedArray(std::vector<double>&& values);

// Drive.imu / Drive.gps: t_s (seconds from the first IMU sample, as the solvers' series), time_ns
// (Unix time [ns]) and the SI columns in the vehicle frame (docs/conventions.md).
py::dict ImuColumns(const Drive& drive);
py::dict GpsColumns(const Drive& drive);
py::list WarningList(const std::vector<Warning>& warnings);
// The simulator's truth (NAME.truth.csv as sim::ReadTruthCsv reads it): per IMU sample, and its
// constants.
py::dict TruthObject(const sim::Truth& truth);

py::dict ClosedFormObject(cli::ClosedFormOutputs&& outputs);
py::dict OptimiseObject(pipeline::OptimiseResult&& result);
py::dict ComparisonColumns(const pipeline::ComparisonTable& table);
py::dict RunObject(cli::run::RunData&& data);

}  // namespace nav::python
