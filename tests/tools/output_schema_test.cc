// Every file nav closed-form, nav optimise, nav compare and nav run write meets its definition
// (nav/output/output_files.h): header, field count, numbers where numbers are required, TUM lines;
// and a file name has one schema in every command and folder.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "commands.h"
#include "common/command_output.h"
#include "common/output_check.h"
#include "common/test_support.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/output/output_files.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav {
namespace {

namespace fs = std::filesystem;

// The unit a column's name ends with: "_mps2" is m/s^2, "_T" tesla, ...
const std::map<std::string, std::string>& SuffixUnits() {
  static const std::map<std::string, std::string> units = {
      {"_s", "s"},         {"_m", "m"},           {"_m2", "m^2"},  {"_rad", "rad"},
      {"_deg", "deg"},     {"_T", "T"},           {"_mps", "m/s"}, {"_mps2", "m/s^2"},
      {"_radps", "rad/s"}, {"_radps2", "rad/s^2"}};
  return units;
}

TEST(OutputDefinitions, NamesAreUniqueAndColumnNamesCarryTheirUnits) {
  std::set<std::string_view> names;
  for (const output::FileSpec& spec : output::OutputFiles()) {
    EXPECT_TRUE(names.insert(spec.name).second) << spec.name << " defined twice";
    EXPECT_FALSE(spec.frame.empty()) << spec.name;
    std::set<std::string_view> columns;
    for (const output::ColumnSpec& c : spec.columns) {
      EXPECT_TRUE(columns.insert(c.name).second) << spec.name << ": " << c.name << " twice";
      if (spec.kind != output::FileKind::kCsv) continue;
      const std::string name(c.name);
      const auto underscore = name.rfind('_');
      const auto unit = underscore == std::string::npos
                            ? SuffixUnits().end()
                            : SuffixUnits().find(name.substr(underscore));
      if (unit != SuffixUnits().end()) {
        EXPECT_EQ(c.unit, unit->second) << spec.name << ": " << name;
      } else if (c.type != output::ColumnType::kText) {
        EXPECT_TRUE(c.unit == "-" || c.unit == "%")
            << spec.name << ": " << name << " [" << c.unit << "] has no unit suffix";
      }
    }
  }
  // The name/value tables share one column order.
  for (const char* name :
       {"constants.csv", "mag_calibration.csv", "lever_arm.csv", "joint_globals.csv"}) {
    const auto& columns = output::OutputFile(name).columns;
    ASSERT_EQ(columns.size(), 6u) << name;
    const char* expected[] = {"name", "value", "unit", "sigma", "ci95_low", "ci95_high"};
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(columns[i].name, expected[i]) << name;
  }
  // Time is t_s everywhere.
  for (const output::FileSpec& spec : output::OutputFiles()) {
    for (const output::ColumnSpec& c : spec.columns) EXPECT_NE(c.name, "time_s") << spec.name;
  }
}

// docs/formats/outputs.md lists every definition with its header row.
TEST(OutputDefinitions, TheDocsListEveryFileWithItsColumns) {
  std::ifstream in(testing::SourcePath("docs/formats/outputs.md"));
  ASSERT_TRUE(in) << "docs/formats/outputs.md";
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const output::FileSpec& spec : output::OutputFiles()) {
    EXPECT_NE(doc.find("| `" + std::string(spec.name) + "` |"), std::string::npos) << spec.name;
    if (spec.kind != output::FileKind::kCsv) continue;
    std::string header;
    for (const output::ColumnSpec& c : spec.columns) {
      header += (header.empty() ? "" : ",") + std::string(c.name);
    }
    EXPECT_NE(doc.find("`" + header + "`"), std::string::npos) << spec.name << ": " << header;
  }
}

// Every file under `dir`, relative to it.
std::vector<std::string> FilesUnder(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), dir).string());
  }
  return files;
}

std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

class OutputSchema : public ::testing::Test {
 protected:
  // A donuts recording and a short city drive as ROS1 bags, and the four commands on them.
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::ScratchDir("OutputSchema"));
    sim::SimulationConfig config;
    config.seed = 61;
    const sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(4, 10.0, 3.0));
    config.seed = 62;
    const sim::SimulatedDrive drive = sim::Simulate(
        config, sim::ParseRouteText("yaw_deg 90\nspeed 12\nstraight 200\nturn left 15 90\n"
                                    "straight 300\nstop 10\nturn right 20 90\nstraight 200\n"
                                    "uturn left 10\nstraight 300\nstop 8\n",
                                    "city", 13.0));
    const std::string circles = *dir_ + "/circles.bag", bag = *dir_ + "/drive.bag";
    WriteRos1BagFile(circles, DriveToTables(donuts.drive));
    WriteRos1BagFile(bag, DriveToTables(drive.drive));
    const std::vector<std::string> in = {"--calibration", circles, "--drive", bag};
    const std::vector<std::string> outages = {"--outage-durations", "30", "--outage-spacing", "60",
                                              "--outage-margin",    "20"};
    auto run = [&](const std::string& name, int (*command)(const std::vector<std::string>&),
                   std::vector<std::string> extra) {
      std::vector<std::string> args = in;
      args.push_back("--out");
      args.push_back(*dir_ + "/" + name);
      args.insert(args.end(), extra.begin(), extra.end());
      int status = -1;
      testing::CommandOutput(command, args, &status);
      EXPECT_EQ(status, 0) << name;
    };
    run("closed-form", cli::RunClosedForm, outages);
    run("optimise", cli::RunOptimise, {});
    std::vector<std::string> compare = outages;
    compare.insert(compare.end(), {"--outage-metric", "false"});
    run("compare", cli::RunCompare, compare);
    std::vector<std::string> nav_run = outages;
    nav_run.insert(nav_run.end(), {"--figures", "false", "--outage-solves", "false"});
    run("run", cli::RunRun, nav_run);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* OutputSchema::dir_ = nullptr;

TEST_F(OutputSchema, EveryFileOfEveryCommandMeetsItsDefinition) {
  // header of each file name -> the commands' files that have it
  std::map<std::string, std::map<std::string, std::vector<std::string>>> headers;
  for (const char* command : {"closed-form", "optimise", "compare", "run"}) {
    const std::string out = *dir_ + "/" + command;
    const std::vector<std::string> files = FilesUnder(out);
    EXPECT_GE(files.size(), 2u) << command;
    for (const std::string& file : files) {
      const std::string path = out + "/" + file;
      EXPECT_EQ(testing::CheckOutputFile(path), std::vector<std::string>()) << command;
      const std::string name = fs::path(file).filename().string();
      const output::FileSpec* spec = output::FindOutputFile(name);
      if (spec != nullptr && spec->kind == output::FileKind::kCsv) {
        headers[name][FirstLine(path)].push_back(std::string(command) + "/" + file);
      }
    }
  }
  for (const auto& [name, by_header] : headers) {
    EXPECT_EQ(by_header.size(), 1u) << name << " has " << by_header.size() << " schemas";
  }
  // The files more than one command writes are there in each.
  for (const auto& [name, commands] : std::map<std::string, std::vector<std::string>>{
           {"constants.csv",
            {"closed-form/constants.csv", "run/closed_form/constants.csv",
             "run/optimised/constants.csv"}},
           {"trajectory.csv", {"optimise/trajectory.csv", "run/optimised/trajectory.csv"}},
           {"trajectory.tum", {"optimise/trajectory.tum", "run/optimised/trajectory.tum"}},
           {"mag_calibration.csv",
            {"optimise/mag_calibration.csv", "run/optimised/mag_calibration.csv"}},
           {"lever_arm.csv", {"optimise/lever_arm.csv", "run/optimised/lever_arm.csv"}},
           {"comparison.csv", {"compare/comparison.csv", "run/comparison.csv"}}}) {
    ASSERT_EQ(headers.count(name) + (name == "trajectory.tum"), 1u) << name;
    for (const std::string& file : commands) {
      EXPECT_TRUE(fs::exists(*dir_ + "/" + file)) << file;
    }
  }
}

TEST_F(OutputSchema, OneFramePerFileName) {
  // trajectory.csv is local ENU with yaw wrapped to [-pi, pi] in both commands, and the same
  // estimate: the first keyframe is within metres of the first GPS fix (the origin).
  for (const char* file : {"optimise/trajectory.csv", "run/optimised/trajectory.csv"}) {
    const auto rows = testing::ReadCsvRows(*dir_ + "/" + file);
    ASSERT_GT(rows.size(), 10u) << file;
    for (std::size_t i = 1; i < rows.size(); ++i) {
      ASSERT_LE(std::abs(std::stod(rows[i][3])), M_PI) << file << " row " << i;
    }
    EXPECT_LT(std::hypot(std::stod(rows[1][1]), std::stod(rows[1][2])), 30.0) << file;
  }
  // trajectory_utm.csv holds the same keyframes in the closed form's frame (UTM offsets of the
  // first fix): positions differ from ENU by the grid's convergence only (a rotation under a
  // degree here), yaw unwrapped (continuous).
  const auto enu = testing::ReadCsvRows(*dir_ + "/run/optimised/trajectory.csv");
  const auto utm = testing::ReadCsvRows(*dir_ + "/run/optimised/trajectory_utm.csv");
  ASSERT_EQ(enu.size(), utm.size());
  double largest_step = 0.0;
  for (std::size_t i = 1; i < enu.size(); ++i) {
    EXPECT_EQ(enu[i][0], utm[i][0]);
    const double r_enu = std::hypot(std::stod(enu[i][1]), std::stod(enu[i][2]));
    const double r_utm = std::hypot(std::stod(utm[i][1]), std::stod(utm[i][2]));
    EXPECT_NEAR(r_utm, r_enu, 1e-3 * r_enu + 0.05) << "row " << i;
    if (i > 1) {
      largest_step =
          std::max(largest_step, std::abs(std::stod(utm[i][3]) - std::stod(utm[i - 1][3])));
    }
  }
  EXPECT_LT(largest_step, M_PI) << "trajectory_utm.csv's yaw is unwrapped";
}

}  // namespace
}  // namespace nav
