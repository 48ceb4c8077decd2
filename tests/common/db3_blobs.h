// Rewrites the message blobs of a rosbag2 .db3 (SQLite) in place, for tests that compress or
// damage messages the writer stored plainly.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <sqlite3.h>

namespace nav::testing {

// Replaces each row's `data` of the messages table with rewrite(id, data).
inline void RewriteMessageBlobs(
    const std::string& db3_path,
    const std::function<std::string(std::int64_t, const std::string&)>& rewrite) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db3_path.c_str(), &db), SQLITE_OK) << db3_path;
  sqlite3_stmt* select = nullptr;
  sqlite3_prepare_v2(db, "SELECT id, data FROM messages", -1, &select, nullptr);
  std::vector<std::pair<std::int64_t, std::string>> rows;
  while (sqlite3_step(select) == SQLITE_ROW) {
    const auto* blob = static_cast<const char*>(sqlite3_column_blob(select, 1));
    const std::string data(blob, static_cast<std::size_t>(sqlite3_column_bytes(select, 1)));
    const std::int64_t id = sqlite3_column_int64(select, 0);
    rows.emplace_back(id, rewrite(id, data));
  }
  sqlite3_finalize(select);
  sqlite3_exec(db, "BEGIN", nullptr, nullptr, nullptr);
  sqlite3_stmt* update = nullptr;
  sqlite3_prepare_v2(db, "UPDATE messages SET data = ? WHERE id = ?", -1, &update, nullptr);
  for (const auto& [id, data] : rows) {
    sqlite3_bind_blob(update, 1, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
    sqlite3_bind_int64(update, 2, id);
    EXPECT_EQ(sqlite3_step(update), SQLITE_DONE);
    sqlite3_reset(update);
  }
  sqlite3_finalize(update);
  sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  sqlite3_close(db);
}

}  // namespace nav::testing
