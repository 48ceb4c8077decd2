// libFuzzer target: arbitrary bytes through the message_definition entry point (fuzz_targets.cc).
#include <cstddef>
#include <cstdint>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto& target = nav::fuzz::FindFuzzTarget("message_definition");
  target.run({reinterpret_cast<const char*>(data), size});
  return 0;
}
