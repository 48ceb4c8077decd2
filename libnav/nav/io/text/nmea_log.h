// NMEA text logs: one sentence a line, optionally after a timestamp, as serial loggers and
// students' Python scripts write them:
//   $VNYMR,+016.479,...*62
//   1678937272.738 $GPGGA,032753.00,...*59          Unix seconds, then space / comma / tab
//   2023-03-16T03:27:53.082Z,$GPGGA,...*59          ISO-8601 (no zone: UTC)
//   1678937272.738,b'$VNYMR,...*62\r\n'             a Python bytes repr
// Each sentence type becomes one MessageTable (topic = the tag, "VNYMR", "GPGGA"; message_type =
// "$VNYMR") with the text column `sentence` (the sentence from '$' through its checksum) and,
// when the lines carry timestamps, record_time_ns. The assembler parses the sentences (and counts
// their checksum and field problems); this reader counts the lines it cannot use.
#pragma once

#include <string>
#include <string_view>

#include "nav/io/file_bytes.h"
#include "nav/io/message_table.h"

namespace nav {

// Reads a text log into LogContents (format "nmea-text"). Blank lines and lines starting with
// '#' are ignored. Skipped lines, counted by kind: "no sentence", "bad timestamp",
// "missing timestamp" (a line without one in a log whose first sentence line has one) and
// "unexpected timestamp" (the reverse). Throws nav::Error for an empty file, binary data, or a
// file without any sentence.
LogContents ReadNmeaLog(const ByteView& bytes);
LogContents ReadNmeaLogFile(const std::string& path);

// True when the first non-blank lines (up to 5) each hold a sentence that starts the line or
// follows a single timestamp token. (For format sniffing.)
bool LooksLikeNmeaLog(std::string_view bytes);

}  // namespace nav
