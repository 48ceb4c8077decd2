// Shared by the test suites: where the shared real recordings are, and scratch folders.
#pragma once

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "nav/io/message_table.h"

namespace nav::testing {

// Absolute path of `relative` under ../shared/datasets/real, or "" when ../shared is absent.
std::string SharedRealDataPath(const std::string& relative);

// The project's source folder (for datasets/).
std::string SourcePath(const std::string& relative);

// A fresh, empty folder for one test, removed by the caller's fixture or left for inspection
// under the build folder's test-output/ directory. Named after the test and the process: CTest
// runs each test of a suite in its own process, in parallel, and a suite's SetUpTestSuite must
// not empty the folder a sibling is reading.
std::string ScratchDir(const std::string& test_name);

// The message of the nav::Error that `action` throws, or "(no error)".
std::string ErrorOf(const std::function<void()>& action);

// The column `name` of `table`; throws nav::Error listing the table's columns when it has none.
const Column& ColumnNamed(const MessageTable& table, const std::string& name);

// Whether this build can limit a child process' address space (not under AddressSanitizer, which
// reserves terabytes of shadow memory; the fuzzers' -malloc_limit_mb stands in there).
bool CanLimitAddressSpace();

// Runs `read` in a child process (a death test) whose address space may grow by at most 256 MiB
// beyond this process' (setrlimit RLIMIT_AS), and expects it to finish: returning or throwing
// nav::Error is a pass; std::bad_alloc (the reader allocated what a file claims) or another
// exception fails. Does nothing when !CanLimitAddressSpace().
void ExpectReadWithinBudget(const std::function<void()>& read);

}  // namespace nav::testing

// Skips the current test with a clear message when a shared real recording is absent.
// Skips the current test where CanLimitAddressSpace() is false (tests whose only check is
// ExpectReadWithinBudget).
#define NAV_REQUIRE_ADDRESS_SPACE_LIMIT()                                       \
  if (!::nav::testing::CanLimitAddressSpace()) {                                \
    GTEST_SKIP() << "RLIMIT_AS cannot be used under AddressSanitizer: skipped"; \
  }

#define NAV_REQUIRE_SHARED(path_var, relative)                                              \
  const std::string path_var = ::nav::testing::SharedRealDataPath(relative);                \
  if (path_var.empty()) {                                                                   \
    GTEST_SKIP() << "../shared/datasets/real/" << (relative)                                \
                 << " is absent (a user's clone has no ../shared): real-data test skipped"; \
  }
