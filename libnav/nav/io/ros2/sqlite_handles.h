// Owning handles of SQLite3 connections and statements, and statement preparation, shared by the
// rosbag2 reader (rosbag2.cc) and writer (rosbag2_writer.cc). Internal to libnav/nav/io/ros2.
#pragma once

#include <sqlite3.h>

#include <memory>
#include <string>

#include "nav/core/error.h"

namespace nav::rosbag2_sqlite {

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct StatementFinalizer {
  void operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }
};
using Db = std::unique_ptr<sqlite3, DbCloser>;
using Statement = std::unique_ptr<sqlite3_stmt, StatementFinalizer>;

inline Statement Prepare(sqlite3* db, const std::string& sql, const std::string& path) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &raw, nullptr);
  Statement statement(raw);
  if (rc != SQLITE_OK) {
    throw FileError(path, "SQLite3: " + std::string(sqlite3_errmsg(db)) + " (in: " + sql +
                              "): not a readable rosbag2 database");
  }
  return statement;
}

}  // namespace nav::rosbag2_sqlite
