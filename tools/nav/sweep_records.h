// The sweep folder's files, shared by the local execution, the merge and the Slurm submission:
//   out_dir/sweep.spec                 the spec the folder's runs come from
//   out_dir/loading.args               the loading options, one argument a line
//   out_dir/parts/part-<i>-of-<n>.tsv  slice i's run records, one line each (FormatRecord)
// Not a public interface.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sweep.h"

namespace nav::sweep {

// A metric's value as recorded: "%.9g", "nan" when not finite.
std::string FormatMetric(double value);

// The file's bytes (empty when it cannot be read).
std::string ReadFile(const std::string& path);

// Writes `text` to path atomically: a temporary file in the same folder, fsync, rename.
void WriteAtomically(const std::string& path, const std::string& text);

// out_dir/loading.args: the loading options of the sweep in out_dir, one argument a line. A
// folder whose sweep exists (`existing`) was loaded with the recorded options (none when the file
// is absent); another set is an error, so that one sweep's runs all load the logs alike.
void RecordLoadingArgs(const std::string& out_dir, const std::vector<std::string>& args,
                       bool existing);

// out_dir/parts/part-<i>-of-<n>.tsv of slice s.
std::string PartPath(const std::string& out_dir, const Slice& s);

// Every complete record of every part file (a line cut short by a kill has no newline: ignored).
std::map<std::string, RunRecord> ReadRecords(const std::string& out_dir);

// Opens the slice's part file for appending, first cutting a partial last line; returns the file
// descriptor.
int OpenPart(const std::string& path);

}  // namespace nav::sweep
