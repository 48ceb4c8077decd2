#include "nav/io/load.h"

#include "nav/core/error.h"

namespace nav {

LogContents ReadLogs(const std::vector<std::string>& paths, const LoadOptions&) {
  throw Error("not yet: " + (paths.empty() ? std::string() : paths.front()));
}

Drive LoadDrive(const std::vector<std::string>& paths, const LoadOptions& options) {
  return AssembleDrive(ReadLogs(paths, options), options);
}

}  // namespace nav
