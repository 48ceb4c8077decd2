// Running a `nav` command function (tools/nav/cmd_*.cc) in a test and keeping what it prints.
#pragma once

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace nav::testing {

// The stdout of command(args); its return value goes to *status when given. An exception
// (nav::Error for bad input) is rethrown after the capture is released.
inline std::string CommandOutput(int (*command)(const std::vector<std::string>&),
                                 const std::vector<std::string>& args, int* status = nullptr) {
  ::testing::internal::CaptureStdout();
  int rc = -1;
  try {
    rc = command(args);
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
  if (status) *status = rc;
  return ::testing::internal::GetCapturedStdout();
}

}  // namespace nav::testing
