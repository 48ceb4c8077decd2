#include "command.h"

namespace nav::cli {
int RunInspect(const std::vector<std::string>&) { return 1; }
}  // namespace nav::cli
