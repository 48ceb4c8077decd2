// libFuzzer target: arbitrary bytes through the rosbag2_metadata entry point (fuzz_targets.cc):
// metadata.yaml parsed by yaml-cpp and interpreted by ParseRosbag2Metadata.
#include <cstddef>
#include <cstdint>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto& target = nav::fuzz::FindFuzzTarget("rosbag2_metadata");
  target.run({reinterpret_cast<const char*>(data), size});
  return 0;
}
