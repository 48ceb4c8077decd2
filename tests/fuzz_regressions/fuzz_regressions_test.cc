// Replays every input the fuzzers found (tests/fuzz_regressions/inputs/<target>/) and the
// hand-written seeds (tools/fuzz/seeds/<target>/) through the fuzz targets' own entry points
// (tools/fuzz/fuzz_targets.h): each must be read or rejected with nav::Error; a crash, another
// exception or a sanitizer report (in the sanitizer build) fails.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_support.h"
#include "fuzz_targets.h"
#include "nav/io/file_bytes.h"

namespace nav {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> FilesUnder(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class FuzzRegression : public ::testing::TestWithParam<const char*> {};

TEST_P(FuzzRegression, FoundInputsAndSeedsAreReadOrRejected) {
  const fuzz::FuzzTarget& target = fuzz::FindFuzzTarget(GetParam());
  for (const char* root : {"tests/fuzz_regressions/inputs/", "tools/fuzz/seeds/"}) {
    for (const fs::path& path : FilesUnder(testing::SourcePath(root + std::string(GetParam())))) {
      SCOPED_TRACE(path.string());
      const FileBytes file(path.string());
      EXPECT_NO_THROW(target.run(file.bytes()));
    }
  }
}

std::vector<const char*> TargetNames() {
  std::vector<const char*> names;
  for (const fuzz::FuzzTarget& target : fuzz::FuzzTargets()) names.push_back(target.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzRegression, ::testing::ValuesIn(TargetNames()),
                         [](const auto& param_info) { return std::string(param_info.param); });

TEST(FuzzRegression, EveryInputFolderNamesATarget) {
  for (const char* root : {"tests/fuzz_regressions/inputs", "tools/fuzz/seeds"}) {
    const fs::path dir = testing::SourcePath(root);
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      EXPECT_NO_THROW(fuzz::FindFuzzTarget(entry.path().filename().string())) << entry.path();
    }
  }
}

}  // namespace
}  // namespace nav
