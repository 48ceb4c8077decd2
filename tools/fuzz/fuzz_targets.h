// Entry points of the fuzz targets (tools/fuzz/<name>_fuzz.cc) and of the regression test that
// replays the inputs they found (tests/fuzz_regressions/). Each entry feeds arbitrary bytes to one
// reader the way a user's file reaches it and returns normally when the reader accepts the bytes
// or rejects them with nav::Error (boost::program_options::error for config files). Anything
// else (another exception, a crash, a sanitizer report, a hang, an allocation beyond the fuzzer's
// limit) is a finding.
#pragma once

#include <string_view>
#include <vector>

namespace nav::fuzz {

struct FuzzTarget {
  const char* name;  // the folder of its seeds and regression inputs, e.g. "ros1_bag"
  void (*run)(std::string_view bytes);
};

// Every target, in the order docs/fuzzing.md lists them.
const std::vector<FuzzTarget>& FuzzTargets();

// The target named `name`; throws std::invalid_argument for an unknown name.
const FuzzTarget& FindFuzzTarget(std::string_view name);

}  // namespace nav::fuzz
