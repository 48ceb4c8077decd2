// Reading back the files the commands write and checking them against their definitions
// (nav/output/output_files.h).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace nav::testing {

// The fields of each line of a CSV file (quoted fields unquoted, "" inside as ").
std::vector<std::vector<std::string>> ReadCsvRows(const std::string& path);

// A name/value table (name,value,unit,sigma,ci95_low,ci95_high) as name -> its row's fields.
std::map<std::string, std::vector<std::string>> ReadNameValues(const std::string& path);

// The problems of `path` against the definition of its file name: an undefined name, a header
// other than the definition's columns, a row of another length, a field that is not a number where
// one is required (or not finite where the column must be), a TUM line that is not 8 finite
// numbers with a unit quaternion. Empty when the file meets its definition.
std::vector<std::string> CheckOutputFile(const std::string& path);

}  // namespace nav::testing
