// The sweep folder's files: the append-only part files of run records, read back whole records
// only; files written atomically (temporary file, fsync, rename); the recorded loading options
// (docs/sweep.md).
#include "sweep_records.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nav/core/error.h"

namespace nav::sweep {

namespace fs = std::filesystem;

std::string FormatMetric(double value) {
  if (!std::isfinite(value)) return "nan";
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", value);
  return text;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw FileError(tmp, "cannot create");
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                  ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) throw FileError(path, "cannot write");
}

void RecordLoadingArgs(const std::string& out_dir, const std::vector<std::string>& args,
                       bool existing) {
  const std::string path = (fs::path(out_dir) / "loading.args").string();
  std::string text;
  for (const std::string& arg : args) text += arg + "\n";
  const std::string recorded = fs::exists(path) ? ReadFile(path) : "";
  if (existing && recorded != text) {
    throw FileError(path, "the folder's sweep loaded its logs with other options (" +
                              (recorded.empty() ? std::string("none") : recorded) +
                              "): give the same loading options or use a new --out");
  }
  if (!existing && !text.empty()) WriteAtomically(path, text);
}

std::string PartPath(const std::string& out_dir, const Slice& s) {
  return (fs::path(out_dir) / "parts" /
          ("part-" + std::to_string(s.index) + "-of-" + std::to_string(s.count) + ".tsv"))
      .string();
}

std::map<std::string, RunRecord> ReadRecords(const std::string& out_dir) {
  std::map<std::string, RunRecord> records;
  const fs::path parts = fs::path(out_dir) / "parts";
  if (!fs::is_directory(parts)) return records;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(parts)) {
    if (entry.path().extension() == ".tsv") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string text = ReadFile(file.string());
    std::size_t start = 0;
    for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
      RunRecord r;
      if (ParseRecord(text.substr(start, end - start), &r)) records.emplace(r.id, std::move(r));
    }
  }
  return records;
}

int OpenPart(const std::string& path) {
  const std::string text = fs::exists(path) ? ReadFile(path) : "";
  const std::size_t keep = text.empty() ? 0 : text.rfind('\n') + 1;  // npos + 1 == 0
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) throw FileError(path, "cannot open for appending");
  if (keep != text.size() && ::ftruncate(fd, static_cast<off_t>(keep)) != 0) {
    ::close(fd);
    throw FileError(path, "cannot cut the partial last record");
  }
  return fd;
}

}  // namespace nav::sweep
