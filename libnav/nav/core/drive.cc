#include "nav/core/drive.h"

namespace nav {

bool DriveMetadata::HasWarning(const std::string& code) const {
  for (const Warning& warning : warnings) {
    if (warning.code == code) return true;
  }
  return false;
}

}  // namespace nav
