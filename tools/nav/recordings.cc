#include <ostream>

#include "command.h"
#include "command_api.h"

namespace nav::cli {

Recordings LoadRecordings(const RecordingInputs& in, const std::string& command,
                          const std::string& needs, std::ostream& log) {
  Recordings r;
  r.has_circles = !in.calibration_logs.empty();
  if (r.has_circles) {
    r.circles = LoadDrive(in.calibration_logs, WithSegment(in.load, in.segments.calibration));
  }
  r.drive = LoadDrive(in.drive_logs, WithSegment(in.load, in.segments.drive));
  if (r.has_circles) PrintWarnings(log, "calibration log", r.circles.metadata.warnings);
  PrintWarnings(log, "drive log", r.drive.metadata.warnings);
  RequireDriveImu(r.drive, in.drive_logs, command, needs);
  return r;
}

}  // namespace nav::cli
