// Helpers shared by the test suites: where the shared real recordings are, and scratch folders.
#pragma once

#include <string>

#include <gtest/gtest.h>

namespace nav::testing {

// Absolute path of `relative` under ../shared/datasets/real, or "" when ../shared is absent.
std::string SharedRealDataPath(const std::string& relative);

// The project's source folder (for datasets/).
std::string SourcePath(const std::string& relative);

// A fresh, empty folder for one test, removed by the caller's fixture or left for inspection
// under the build folder's test-output/ directory.
std::string ScratchDir(const std::string& test_name);

}  // namespace nav::testing

// Skips the current test with a clear message when a shared real recording is absent.
#define NAV_REQUIRE_SHARED(path_var, relative)                                              \
  const std::string path_var = ::nav::testing::SharedRealDataPath(relative);                \
  if (path_var.empty()) {                                                                   \
    GTEST_SKIP() << "../shared/datasets/real/" << (relative)                                \
                 << " is absent (a user's clone has no ../shared): real-data test skipped"; \
  }
