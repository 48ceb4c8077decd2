#include "fuzz_targets.h"

#include <sstream>
#include <stdexcept>
#include <string>

#include <boost/program_options.hpp>

#include "command.h"
#include "nav/core/error.h"
#include "nav/io/archives/zip_archive.h"
#include "nav/io/assembly/load.h"
#include "nav/io/codecs/cdr.h"
#include "nav/io/codecs/message_definition.h"
#include "nav/io/codecs/ros1_serialization.h"
#include "nav/io/codecs/ros2_standard_types.h"
#include "nav/io/codecs/ros_standard_types.h"
#include "nav/io/ros1/ros1_bag.h"
#include "nav/io/ros2/mcap.h"
#include "nav/io/ros2/rosbag2.h"
#include "nav/io/text/csv.h"
#include "nav/io/text/nmea.h"
#include "nav/io/text/nmea_log.h"

namespace nav::fuzz {
namespace {

// A type with every shape the decoders handle: strings, fixed, bounded and variable arrays of
// numbers, strings and nested messages.
constexpr std::string_view kRos1ShapesText =
    "std_msgs/Header header\nstring name\nfloat64[] values\nstring[] labels\nuint8[4] flags\n"
    "geometry_msgs/Vector3[] vectors\ngeometry_msgs/Quaternion[2] pair\ntime stamp\n"
    "duration span\nbool ok\nint8 small\nchar c\n";
constexpr std::string_view kRos2ShapesText =
    "std_msgs/Header header\nstring name\nfloat64[] values\nstring[] labels\nuint8[4] flags\n"
    "geometry_msgs/Vector3[] vectors\ngeometry_msgs/Quaternion[2] pair\nint32[<=3] bounded\n"
    "string<=5 short_name\nwstring wide\nbool ok\nint8 small\n";

const std::vector<std::string_view>& Ros1Types() {
  static const std::vector<std::string_view> types = {"fuzz/Shapes", "lab4_driver/Vectornav",
                                                      "sensor_msgs/NavSatFix", "sensor_msgs/Imu"};
  return types;
}

const std::vector<std::string_view>& Ros2Types() {
  static const std::vector<std::string_view> types = {"fuzz/msg/Shapes", "sensor_msgs/msg/Imu",
                                                      "sensor_msgs/msg/NavSatFix",
                                                      "sensor_msgs/msg/MagneticField"};
  return types;
}

// The first byte chooses the type; the rest is the message.
std::string_view PickType(std::string_view& bytes, const std::vector<std::string_view>& types) {
  if (bytes.empty()) return types.front();
  const auto index = static_cast<unsigned char>(bytes.front()) % types.size();
  bytes.remove_prefix(1);
  return types[index];
}

void RunRos1Bag(std::string_view bytes) { ReadRos1Bag({"fuzz.bag", bytes}); }

void RunRos1Deserialize(std::string_view bytes) {
  MessageRegistry registry = Ros1KnownTypes();
  registry.AddDefinition("fuzz/Shapes", kRos1ShapesText, "fuzz");
  const std::string_view type = PickType(bytes, Ros1Types());
  MessageTable table;
  const Ros1Decoder decoder(registry, type, table);
  std::string error;
  decoder.Decode(bytes, table, &error);
}

void RunMessageDefinition(std::string_view bytes) {
  // The first byte chooses the dialect; the text is a concatenated connection definition, as a
  // ROS1 bag's connection record or an MCAP ros2msg schema holds.
  const bool ros2 = !bytes.empty() && (bytes.front() & 1);
  if (!bytes.empty()) bytes.remove_prefix(1);
  MessageRegistry registry(ros2 ? RosDialect::kRos2 : RosDialect::kRos1);
  const std::string type = ros2 ? "fuzz/msg/Main" : "fuzz/Main";
  registry.AddConnectionDefinition(type, bytes, "fuzz");
  registry.CheckComplete(type);
  if (!ros2) registry.Ros1Md5(type);
}

void RunZip(std::string_view bytes) {
  for (const auto& member : ReadZipMembers({"fuzz.zip", bytes})) {
    volatile std::size_t size = member->bytes().size();
    (void)size;
  }
}

void RunCsv(std::string_view bytes) {
  // Two threads split files over 2 MiB; fuzz inputs are smaller, so one thread is the path.
  ReadCsv({"fuzz.csv", bytes});
}

void RunNmea(std::string_view bytes) {
  ParseVnymr(bytes);
  ParseGga(bytes);
  SentenceSpan span;
  FindSentence(bytes, &span);
}

void RunNmeaLog(std::string_view bytes) { ReadNmeaLog({"fuzz.txt", bytes}); }

void RunMcap(std::string_view bytes) { ReadMcap({"fuzz.mcap", bytes}, {}); }

void RunCdr(std::string_view bytes) {
  MessageRegistry registry(RosDialect::kRos2);
  AddRos2StandardTypes(registry);
  registry.AddDefinition("fuzz/msg/Shapes", kRos2ShapesText, "fuzz");
  const std::string_view type = PickType(bytes, Ros2Types());
  const CdrCodec codec(registry, type);
  MessageTable table;
  codec.PrepareTable(table);
  std::string error;
  codec.AppendRow(bytes, 0, table, &error);
}

void RunRosbag2Db3(std::string_view bytes) { ReadRosbag2Db3({"fuzz.db3", bytes}, {}); }

// metadata.yaml: yaml-cpp's parse and nav's interpretation of its tree.
void RunRosbag2Metadata(std::string_view bytes) { ParseRosbag2Metadata(bytes, "metadata.yaml"); }

void RunAssembleCsv(std::string_view bytes) {
  const LogContents contents = ReadCsv({"fuzz.csv", bytes});
  AssembleDrive(contents, LoadOptions{});
}

void RunColumnMap(std::string_view bytes) { ParseColumnMap(bytes, "fuzz.map"); }

void RunConfig(std::string_view bytes) {
  // The loading options every command takes, parsed from a --config file as the CLI does.
  LoadOptions load;
  std::string mounting;
  const auto description = cli::LoadOptionsDescription(load, mounting);
  std::istringstream stream{std::string(bytes)};
  boost::program_options::variables_map values;
  boost::program_options::store(
      boost::program_options::parse_config_file(stream, description, false), values);
  boost::program_options::notify(values);
  cli::FinishLoadOptions(mounting, load);
}

// Runs `read` and accepts nav::Error (and, for config files, po::error) as a rejection.
template <void (*read)(std::string_view)>
void Guarded(std::string_view bytes) {
  try {
    read(bytes);
  } catch (const Error&) {
  } catch (const boost::program_options::error&) {
  }
}

}  // namespace

const std::vector<FuzzTarget>& FuzzTargets() {
  static const std::vector<FuzzTarget> targets = {
      {"ros1_bag", Guarded<RunRos1Bag>},
      {"ros1_deserialize", Guarded<RunRos1Deserialize>},
      {"message_definition", Guarded<RunMessageDefinition>},
      {"zip", Guarded<RunZip>},
      {"csv", Guarded<RunCsv>},
      {"nmea", Guarded<RunNmea>},
      {"nmea_log", Guarded<RunNmeaLog>},
      {"mcap", Guarded<RunMcap>},
      {"cdr", Guarded<RunCdr>},
      {"rosbag2_db3", Guarded<RunRosbag2Db3>},
      {"rosbag2_metadata", Guarded<RunRosbag2Metadata>},
      {"assemble_csv", Guarded<RunAssembleCsv>},
      {"column_map", Guarded<RunColumnMap>},
      {"config", Guarded<RunConfig>},
  };
  return targets;
}

const FuzzTarget& FindFuzzTarget(std::string_view name) {
  for (const FuzzTarget& target : FuzzTargets()) {
    if (name == target.name) return target;
  }
  throw std::invalid_argument("unknown fuzz target " + std::string(name));
}

}  // namespace nav::fuzz
