// `nav simulate` through its command function, and the embedded default data: the committed
// datasets/default files are exactly what their configs regenerate, and they load.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "command.h"
#include "commands.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/assembly/load.h"

namespace nav::cli {

namespace {

std::string Simulate(const std::vector<std::string>& args) {
  ::testing::internal::CaptureStdout();
  try {
    RunSimulate(args);
  } catch (...) {
    ::testing::internal::GetCapturedStdout();
    throw;
  }
  return ::testing::internal::GetCapturedStdout();
}

std::string ReadAll(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::stringstream buffer;
  buffer << file.rdbuf();
  return buffer.str();
}

TEST(SimulateCommand, HelpDocumentsEveryParameterWithUnits) {
  const std::string help = Simulate({"--help"});
  for (const char* expected : {"--imu-rate",
                               "[Hz]",
                               "--lever-arm-x",
                               "x_c",
                               "--accel-noise-density-ug",
                               "[ug/sqrt(Hz)]",
                               "--gyro-noise-density-dps",
                               "[deg/s/sqrt(Hz)]",
                               "--hard-iron-ut",
                               "--soft-iron",
                               "--gps-outage",
                               "--hdop",
                               "--seed",
                               "--duration",
                               "--format",
                               "--mag-unit",
                               "--route",
                               "--route-from-gps",
                               "--donuts",
                               "--out",
                               "(=140)",
                               "(=52)"}) {
    EXPECT_NE(help.find(expected), std::string::npos) << expected;
  }
}

TEST(SimulateCommand, NeedsExactlyOneRouteSource) {
  const std::string out = testing::ScratchDir("simulate_sources");
  EXPECT_THROW(Simulate({"--out", out}), po::error);
  EXPECT_THROW(Simulate({"--donuts", "--route", "x.txt", "--out", out}), po::error);
  EXPECT_THROW(Simulate({"--donuts", "--out", out, "--format", "xls"}), Error);
  EXPECT_THROW(Simulate({"--donuts", "--out", out, "--hard-iron-ut", "1,2"}), Error);
  EXPECT_THROW(Simulate({"--route", "/nonexistent/route.txt", "--out", out}), Error);
}

TEST(SimulateCommand, WritesTheDriveAndTruthFiles) {
  const std::string out = testing::ScratchDir("simulate_files");
  const std::string text = Simulate({"--donuts", "--donut-circles", "2", "--out", out, "--format",
                                     "csv", "--name", "d", "--gps-outage", "20:5", "--seed", "3"});
  EXPECT_NE(text.find("IMU samples"), std::string::npos);
  for (const char* file :
       {"d.imu.csv", "d.gps.csv", "d.truth.csv", "d.truth.tum", "d.truth_gps.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / file)) << file;
  }
  const Drive drive = LoadDrive({out + "/d.imu.csv", out + "/d.gps.csv"}, LoadOptions{});
  EXPECT_GT(drive.imu.size(), 1000u);
  EXPECT_EQ(drive.metadata.gps.gaps.size(), 1u);
}

// The committed default data is what its checked-in configs produce (run from the source folder,
// where the configs' relative route path resolves): the truth files byte for byte, the bags
// message for message through the reader (so a change of the writer's byte layout alone does not
// fail this test, a change of the numbers does).
TEST(DefaultData, CommittedFilesAreWhatTheConfigsGenerate) {
  const std::string source = testing::SourcePath("");
  const std::string out = testing::ScratchDir("default_data");
  struct RestoreDirectory {
    std::filesystem::path cwd = std::filesystem::current_path();
    ~RestoreDirectory() { std::filesystem::current_path(cwd); }
  } restore;
  std::filesystem::current_path(source);
  for (const std::string name : {"circles", "drive"}) {
    Simulate({"--config", "datasets/default/" + name + ".cfg", "--out", out});
    for (const std::string suffix : {".truth.csv", ".truth.tum", ".truth_gps.csv"}) {
      const std::string committed = ReadAll("datasets/default/" + name + suffix);
      ASSERT_FALSE(committed.empty()) << name << suffix;
      EXPECT_TRUE(committed == ReadAll(out + "/" + name + suffix))
          << name << suffix << " differs from what datasets/default/" << name
          << ".cfg generates: rerun tools/make_default_datasets.sh";
    }
    const LogContents committed = ReadLogs({"datasets/default/" + name + ".bag"}, LoadOptions{});
    const LogContents fresh = ReadLogs({out + "/" + name + ".bag"}, LoadOptions{});
    ASSERT_EQ(committed.tables.size(), fresh.tables.size()) << name;
    for (std::size_t t = 0; t < fresh.tables.size(); ++t) {
      const MessageTable& a = committed.tables[t];
      const MessageTable& b = fresh.tables[t];
      ASSERT_EQ(a.topic, b.topic);
      ASSERT_EQ(a.size(), b.size()) << name << " " << a.topic;
      EXPECT_EQ(a.record_time_ns, b.record_time_ns) << name << " " << a.topic;
      ASSERT_EQ(a.columns.size(), b.columns.size()) << name << " " << a.topic;
      for (std::size_t c = 0; c < a.columns.size(); ++c) {
        const Column& x = a.columns[c];
        const Column* y = b.Find(x.name);
        ASSERT_NE(y, nullptr) << x.name;
        bool same = x.texts == y->texts && x.numbers.size() == y->numbers.size();
        for (std::size_t i = 0; same && i < x.numbers.size(); ++i) {
          same = x.numbers[i] == y->numbers[i] ||
                 (std::isnan(x.numbers[i]) && std::isnan(y->numbers[i]));
        }
        EXPECT_TRUE(same) << name << " " << a.topic << " column " << x.name
                          << " differs: rerun tools/make_default_datasets.sh";
      }
    }
  }
}

TEST(DefaultData, BagsLoadAsTheLabLogsDo) {
  const std::string source = testing::SourcePath("datasets/default/");
  const Drive circles = LoadDrive({source + "circles.bag"}, LoadOptions{});
  EXPECT_EQ(circles.imu.size(), 7098u);
  EXPECT_EQ(circles.gps.size(), 174u);
  EXPECT_EQ(circles.metadata.mag_unit_detected, "gauss");
  EXPECT_EQ(circles.imu.raw_sentences.size(), circles.imu.size());
  const Drive drive = LoadDrive({source + "drive.bag"}, LoadOptions{});
  EXPECT_EQ(drive.imu.size(), 37521u);
  EXPECT_EQ(drive.gps.size(), 913u);
  EXPECT_NEAR(drive.metadata.imu.duration_s, 938.0, 0.1);
  EXPECT_EQ(drive.metadata.gps.gaps.size(), 1u);
}

}  // namespace
}  // namespace nav::cli
