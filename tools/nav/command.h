// The `nav` program: one executable with subcommands (like git or colmap). Each subcommand is a
// function taking its arguments; options come from the command line and, with --config FILE, from
// a Boost.Program_options config file (key = value, [section] prefixes), command line first.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "nav/io/assembly/load.h"

namespace nav::cli {

namespace po = boost::program_options;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>& args);
};

// Every subcommand, in the order `nav --help` lists them (commands.cc).
const std::vector<Command>& Commands();

// Parses `args` against `options` (+ --help and --config). Prints help and returns false when
// --help was given. Throws po::error for bad options and nav::Error for an unreadable config.
bool ParseCommandLine(const std::string& command, const std::string& usage,
                      const std::vector<std::string>& args, po::options_description& options,
                      const po::positional_options_description& positional,
                      po::variables_map& values);

// The loading options every command that opens logs shares (frame, clocks, --msg-path, ...).
// The returned description writes into `load` and `mounting` when notified.
po::options_description LoadOptionsDescription(LoadOptions& load, std::string& mounting);

// The recording segment of each role's logs, for one log that holds both recordings (the circles,
// then after a pause the drive): --calibration-segment / --drive-segment N (1 = the first, as
// nav inspect lists them; 0: --segment's choice).
struct RoleSegments {
  int calibration = 0;
  int drive = 0;
};
po::options_description RoleSegmentsDescription(RoleSegments& segments);

// `load` with its recording segment replaced by `segment` when that is not 0.
LoadOptions WithSegment(const LoadOptions& load, int segment);

// The options of `description` that the user set (command line or --config), as arguments that
// give them again ("--imu-topic", "/imu", "--msg-path", "a", "--msg-path", "b"), in the
// description's order. Options of types other than string, string list, int and double are an
// error (a programming error: every loading option is one of those).
std::vector<std::string> SetOptionsAsArguments(const po::variables_map& values,
                                               const po::options_description& description);

// Throws nav::Error when the drive loaded from `files` has fewer than 2 IMU samples, naming the
// files, the count and the loader's skips (a stream whose every row was unreadable, a truncated
// log): "the drive (a.csv, b.csv) has 1 IMU sample (...): nav compare needs <needs>".
void RequireDriveImu(const Drive& drive, const std::vector<std::string>& files,
                     const std::string& command, const std::string& needs);

// Throws nav::Error when both a circles recording and a calibration file are given.
void RequireOneCalibrationSource(const std::vector<std::string>& calibration_logs,
                                 const std::string& calibration_file);

// A double option with a default that --help prints as written ("0.3", not
// "0.29999999999999999").
po::typed_value<double>* DoubleValue(double* target, double default_value);

// Applies the parsed mounting name to `load` (throws nav::Error for an unknown name).
void FinishLoadOptions(const std::string& mounting, LoadOptions& load);

// Prints every warning as "warning (WHAT) code: message" on stdout (the loader's decisions).
void PrintWarnings(const std::string& what, const std::vector<Warning>& warnings);
// The same on `out`.
void PrintWarnings(std::ostream& out, const std::string& what,
                   const std::vector<Warning>& warnings);

}  // namespace nav::cli
