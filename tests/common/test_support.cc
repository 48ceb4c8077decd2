#include "common/test_support.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>

#include "nav/core/error.h"

#if defined(__SANITIZE_ADDRESS__)
#define NAV_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NAV_TEST_ASAN 1
#endif
#endif

namespace nav::testing {
namespace {

// This process' address-space size [bytes] (/proc/self/statm: the first field, in pages).
std::size_t AddressSpaceBytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

// Limits the address space to 256 MiB more than now and runs `read`: 0 when it returns or throws
// nav::Error, 1 on std::bad_alloc, 2 on another exception (the child's exit code).
int ReadUnderLimit(const std::function<void()>& read) {
  constexpr std::size_t kBudget = std::size_t{256} << 20;
  const rlim_t limit = AddressSpaceBytes() + kBudget;
  const rlimit address_space{limit, limit};
  setrlimit(RLIMIT_AS, &address_space);
  try {
    read();
  } catch (const Error&) {
  } catch (const std::bad_alloc&) {
    return 1;
  } catch (...) {
    return 2;
  }
  return 0;
}

}  // namespace

std::string SharedRealDataPath(const std::string& relative) {
  const std::filesystem::path path =
      std::filesystem::path(NAV_SHARED_DIR) / "datasets" / "real" / relative;
  std::error_code error;
  if (!std::filesystem::exists(path, error)) return "";
  return std::filesystem::weakly_canonical(path, error).string();
}

std::string SourcePath(const std::string& relative) {
  return (std::filesystem::path(NAV_SOURCE_DIR) / relative).string();
}

std::string ScratchDir(const std::string& test_name) {
  const std::filesystem::path dir = std::filesystem::path(NAV_BINARY_DIR) / "test-output" /
                                    (test_name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

const Column& ColumnNamed(const MessageTable& table, const std::string& name) {
  const Column* column = table.Find(name);
  if (column == nullptr) {
    std::string names;
    for (const Column& c : table.columns) names += " '" + c.name + "'";
    throw Error("no column '" + name + "', columns:" + names);
  }
  return *column;
}

std::string ErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& error) {
    return error.what();
  }
  return "(no error)";
}

bool CanLimitAddressSpace() {
#ifdef NAV_TEST_ASAN
  return false;
#else
  return true;
#endif
}

void ExpectReadWithinBudget(const std::function<void()>& read) {
  if (!CanLimitAddressSpace()) return;
  EXPECT_EXIT(std::_Exit(ReadUnderLimit(read)), ::testing::ExitedWithCode(0), "");
}

}  // namespace nav::testing
