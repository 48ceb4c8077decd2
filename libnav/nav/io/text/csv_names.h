// The naming of a CSV table's columns (csv.h): rostopic's flattened arrays, the last component of
// a dotted name, unique names, the file stem that prefixes a headerless table, the user's column
// map. Internal to nav/io: csv.cc names its columns with these.
#pragma once

#include <string>
#include <vector>

#include "nav/io/text/csv.h"

namespace nav::csv {

// rostopic echo -p flattens fixed arrays as name0, name1...: "orientation_covariance3" ->
// "orientation_covariance[3]" (only for covariance arrays, whose names are unambiguous).
std::string RostopicArrayName(const std::string& name);
// "a.b.c" -> "c".
std::string LastComponent(const std::string& name);
// Makes names unique ("x", "x_2", "x_3") and fills empty ones with colN.
void MakeNamesUnique(std::vector<std::string>* names);
// "dir/drive.imu.csv" -> "drive.imu"; "archive.zip:member.csv" -> "member".
std::string FileStem(const std::string& path);
// Applies the column map to `names` (the columns of `file`); returns the renames done ("a -> b").
// Throws nav::Error naming the map's line when a mapped name already names another column.
std::vector<std::string> ApplyColumnMap(const ColumnMap& map, const std::string& file,
                                        std::vector<std::string>* names);

}  // namespace nav::csv
