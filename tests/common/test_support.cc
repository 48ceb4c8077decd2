#include "common/test_support.h"

#include <filesystem>

namespace nav::testing {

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
  const std::filesystem::path dir =
      std::filesystem::path(NAV_BINARY_DIR) / "test-output" / test_name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace nav::testing
