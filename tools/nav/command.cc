#include "command.h"

#include <cstdio>
#include <fstream>
#include <iostream>

#include "nav/core/error.h"
#include "nav/core/strings.h"

namespace nav::cli {

bool ParseCommandLine(const std::string& command, const std::string& usage,
                      const std::vector<std::string>& args, po::options_description& options,
                      const po::positional_options_description& positional,
                      po::variables_map& values) {
  po::options_description generic("General");
  std::string config_file;
  generic.add_options()("help,h", "print this help")(
      "config", po::value<std::string>(&config_file),
      "read options from FILE too (Boost.Program_options syntax: key = value; the command line "
      "wins)");
  po::options_description all;
  all.add(options).add(generic);

  po::store(po::command_line_parser(args).options(all).positional(positional).run(), values);
  if (values.count("help")) {
    std::cout << "Usage: nav " << command << " " << usage << "\n\n" << all << "\n";
    return false;
  }
  if (values.count("config")) {
    const std::string path = values["config"].as<std::string>();
    std::ifstream stream(path);
    if (!stream) throw FileError(path, "cannot open config file");
    po::store(po::parse_config_file(stream, options, /*allow_unregistered=*/false), values);
  }
  po::notify(values);
  return true;
}

po::options_description LoadOptionsDescription(LoadOptions& load, std::string& mounting) {
  po::options_description description("Loading logs");
  description.add_options()(
      "mounting", po::value<std::string>(&mounting)->default_value("forward"),
      "IMU mounting: forward (VN-100 x forward, y right, z down), backward (x pointing to the "
      "rear), vehicle (already x forward, y left, z up)")(
      "msg-path", po::value<std::vector<std::string>>(&load.msg_paths)->composing(),
      "folder searched for ROS .msg files like a workspace (<dir>/<pkg>/msg/<Type>.msg); "
      "repeatable")("column-map", po::value<std::string>(&load.column_map_file),
                    "file mapping CSV columns to fields (docs/formats/csv-nmea.md)")(
      "imu-topic", po::value<std::string>(&load.imu_topic), "IMU topic (default: detected)")(
      "gps-topic", po::value<std::string>(&load.gps_topic), "GPS topic (default: detected)")(
      "imu-clock", po::value<std::string>(&load.imu_clock)->default_value("auto"),
      "IMU time source: auto, header or record")(
      "gps-clock", po::value<std::string>(&load.gps_clock)->default_value("auto"),
      "GPS time source: auto, header or record")(
      "segment-gap", po::value<double>(&load.segment_gap_s)->default_value(60.0),
      "a pause longer than this splits the log into recording segments [s]")(
      "segment", po::value<int>(&load.segment)->default_value(0),
      "use only this recording segment of the log (1 = the first; nav inspect lists them); 0 "
      "uses the whole log [-]")(
      "gap-factor", po::value<double>(&load.gap_factor)->default_value(5.0),
      "an interval longer than this many nominal periods is reported as a gap [-]")(
      "min-imu-rate", po::value<double>(&load.min_imu_rate_hz)->default_value(10.0),
      "IMU rates below this are reported as too low for gyro integration [Hz]")(
      "mag-unit", po::value<std::string>(&load.mag_unit)->default_value("auto"),
      "magnetometer unit of the decoded fields: auto (from a $VNYMR cross-check or the field "
      "magnitude), tesla, gauss or microtesla")(
      "gyro-unit", po::value<std::string>(&load.gyro_unit)->default_value("auto"),
      "gyro unit of the decoded fields: auto, rad/s, deg/s or rad/s-twice (converted to rad/s "
      "twice by a driver: pi/180 too small)");
  return description;
}

po::options_description RoleSegmentsDescription(RoleSegments& segments) {
  po::options_description description("Recording segments per role");
  description.add_options()(
      "calibration-segment", po::value<int>(&segments.calibration)->default_value(0),
      "use only this recording segment of the calibration logs (0: as --segment) [-]")(
      "drive-segment", po::value<int>(&segments.drive)->default_value(0),
      "use only this recording segment of the drive logs (0: as --segment) [-]");
  return description;
}

LoadOptions WithSegment(const LoadOptions& load, int segment) {
  LoadOptions role = load;
  if (segment != 0) role.segment = segment;
  return role;
}

std::vector<std::string> SetOptionsAsArguments(const po::variables_map& values,
                                               const po::options_description& description) {
  std::vector<std::string> args;
  for (const auto& option : description.options()) {
    const std::string name = option->long_name();
    if (!values.count(name) || values[name].defaulted()) continue;
    const boost::any& value = values[name].value();
    std::vector<std::string> texts;
    if (const auto* text = boost::any_cast<std::string>(&value)) {
      texts = {*text};
    } else if (const auto* list = boost::any_cast<std::vector<std::string>>(&value)) {
      texts = *list;
    } else if (const auto* integer = boost::any_cast<int>(&value)) {
      texts = {std::to_string(*integer)};
    } else if (const auto* number = boost::any_cast<double>(&value)) {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "%.17g", *number);
      texts = {buffer};
    } else {
      throw Error("--" + name + ": cannot be passed on (not a string, list, int or double)");
    }
    for (const std::string& text : texts) args.insert(args.end(), {"--" + name, text});
  }
  return args;
}

void RequireOneCalibrationSource(const std::vector<std::string>& calibration_logs,
                                 const std::string& calibration_file) {
  if (!calibration_logs.empty() && !calibration_file.empty()) {
    throw Error("give either --calibration (the circles) or --calibration-file, not both");
  }
}

void RequireDriveImu(const Drive& drive, const std::vector<std::string>& files,
                     const std::string& command, const std::string& needs) {
  const std::size_t n = drive.imu.size();
  if (n >= 2) return;
  std::string skipped;
  for (const auto& [kind, count] : drive.metadata.skipped.counts()) {
    AppendToList(skipped, std::to_string(count) + " " + kind);
  }
  throw Error("the drive (" + Join(files) + ") has " + std::to_string(n) +
              (n == 1 ? " IMU sample" : " IMU samples") +
              (skipped.empty() ? std::string() : " (skipped: " + skipped + ")") + ": nav " +
              command + " needs " + needs);
}

po::typed_value<double>* DoubleValue(double* target, double default_value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.10g", default_value);
  return po::value<double>(target)->default_value(default_value, text);
}

void FinishLoadOptions(const std::string& mounting, LoadOptions& load) {
  load.mounting = ParseSensorMounting(mounting);
}

void PrintWarnings(std::ostream& out, const std::string& what,
                   const std::vector<Warning>& warnings) {
  for (const Warning& w : warnings) {
    out << "warning (" << what << ") " << w.code << ": " << w.message << "\n";
  }
}

void PrintWarnings(const std::string& what, const std::vector<Warning>& warnings) {
  PrintWarnings(std::cout, what, warnings);
}

}  // namespace nav::cli
