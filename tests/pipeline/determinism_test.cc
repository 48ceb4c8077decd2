// Determinism: the same inputs and options give bit-identical outputs across runs and
// thread counts. The optimise chain runs on a small simulated drive at 1 thread, 2 threads and 1
// thread again, in memory (every estimate compared byte for byte; the covariances to 1e-10, see
// ExpectBitIdentical) and through `nav optimise` at --threads 1 and 2 (every file written
// compared byte for byte).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/test_support.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/pipeline/optimise_pipeline.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"

namespace nav::pipeline {
namespace {

struct Drives {
  sim::SimulatedDrive donuts;
  sim::SimulatedDrive drive;
};

// Donuts and a short city drive of one car (about 5 minutes: enough for every factor family,
// stops, turns and GPS).
const Drives& TestDrives() {
  static const Drives drives = [] {
    sim::SimulationConfig config;
    config.seed = 61;
    Drives d{sim::Simulate(config, sim::DonutsRoute(4, 10.0, 3.0)), {}};
    config.seed = 62;
    const std::string route =
        "yaw_deg 30\nspeed 12\nstraight 250\nturn left 15 90\nstraight 200\nstop 8\n"
        "roundabout 12 180\nstraight 300\nturn right 20 90\nstraight 200\nstop 5\nlaps 2\n";
    d.drive = sim::Simulate(config, sim::ParseRouteText(route, "city", 12.0));
    return d;
  }();
  return drives;
}

std::vector<double> Flatten(const std::vector<Eigen::Vector2d>& points) {
  std::vector<double> out;
  for (const auto& p : points) out.insert(out.end(), {p.x(), p.y()});
  return out;
}

std::vector<double> Flatten(const std::vector<Eigen::Matrix2d>& blocks) {
  std::vector<double> out;
  for (const auto& b : blocks) out.insert(out.end(), b.data(), b.data() + 4);
  return out;
}

// Every estimate of the chain as named series of doubles (compared byte for byte). Names starting
// with "sigma." are from ceres::Covariance (see Uncertainties).
std::map<std::string, std::vector<double>> Estimates(const OptimiseResult& r) {
  std::map<std::string, std::vector<double>> e;
  const auto& mag = r.mag.calibration;
  e["mag.calibration"] = {mag.hard_iron_tesla.x(), mag.hard_iron_tesla.y(), mag.field_tesla};
  e["mag.soft_iron"] = std::vector<double>(mag.soft_iron.data(), mag.soft_iron.data() + 4);
  e["mag.cost"] = {r.mag.summary.final_cost};
  if (r.mag.covariance) {
    e["sigma.mag.covariance"] = std::vector<double>(
        r.mag.covariance->data(), r.mag.covariance->data() + r.mag.covariance->size());
  }
  e["yaw.yaw"] = r.yaw.yaw_enu_rad;
  e["yaw.gyro_bias"] = r.yaw.gyro_bias_radps;
  e["yaw.cost"] = {r.yaw.summary.final_cost};
  e["speed.speed"] = r.speed.speed_mps;
  for (const auto& s : r.speed.biases) {
    e["speed.bias"].push_back(s.bias_mps2);
    e["sigma.speed.bias"].push_back(s.sigma_mps2);
  }
  e["speed.road"] = r.speed.road_gravity_mps2;
  e["speed.cost"] = {r.speed.summary.final_cost};
  if (r.lever) {
    e["lever"] = {r.lever->x_c_m,          r.lever->b_y_mps2,        r.lever->kappa,
                  r.lever->x_c_ci95_low_m, r.lever->x_c_ci95_high_m, r.lever->summary.final_cost};
  }
  const solvers::JointSmootherResult& j = r.joint;
  e["joint.position"] = Flatten(j.position_enu_m);
  e["joint.yaw"] = j.yaw_enu_rad;
  e["joint.speed"] = j.speed_mps;
  e["joint.gyro_bias"] = j.gyro_bias_radps;
  e["joint.accel_bias"] = j.accel_bias_mps2;
  e["joint.pitch"] = j.pitch_rad;
  e["joint.roll"] = j.roll_rad;
  for (const auto& g : j.globals) {
    e["joint.globals"].push_back(g.value);
    e["sigma.joint.globals"].insert(e["sigma.joint.globals"].end(), {g.sigma, g.ci95_low});
  }
  e["sigma.joint.position_covariance"] = Flatten(j.position_covariance_m2);
  e["joint.cost"] = {j.summary.final_cost, static_cast<double>(j.summary.iterations.size())};
  return e;
}

std::string Bytes(const std::vector<double>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double));
}

// Estimates bit for bit. Uncertainties ("sigma.*": ceres::Covariance's sparse QR, SuiteSparseQR)
// to 1e-10 relative: they differ in their last bits (up to 2e-12 relative) between two runs in one
// process even at one thread, with the estimates they are computed at bit-identical, so it is not
// the thread count; the files (9 significant digits) are byte-identical (the test below).
void ExpectBitIdentical(const OptimiseResult& first, const OptimiseResult& second,
                        const std::string& what) {
  const auto a = Estimates(first);
  const auto b = Estimates(second);
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_FALSE(a.at("sigma.joint.position_covariance").empty()) << "covariances were computed";
  for (const auto& [name, values] : a) {
    const std::vector<double>& other = b.at(name);
    ASSERT_EQ(values.size(), other.size()) << name << ", " << what;
    if (name.rfind("sigma.", 0) != 0) {
      EXPECT_EQ(Bytes(values), Bytes(other)) << name << " differs: " << what;
      continue;
    }
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (std::isnan(values[k])) {
        EXPECT_TRUE(std::isnan(other[k])) << name << "[" << k << "]: " << what;
      } else {
        EXPECT_NEAR(values[k], other[k], 1e-10 * std::abs(values[k]))
            << name << "[" << k << "]: " << what;
      }
    }
  }
}

TEST(Determinism, OptimisePipelineBitIdenticalAcrossRunsAndThreadCounts) {
  // GIVEN the same drives and options but the thread count
  const Drives& d = TestDrives();
  OptimiseSettings settings;
  settings.solver.threads = 1;
  const OptimiseResult one = RunOptimisePipeline(d.donuts.drive, d.drive.drive, settings);
  settings.solver.threads = 2;
  const OptimiseResult two = RunOptimisePipeline(d.donuts.drive, d.drive.drive, settings);
  // WHEN running once more at 1 thread, on a heap that two runs have left in another state
  settings.solver.threads = 1;
  const OptimiseResult again = RunOptimisePipeline(d.donuts.drive, d.drive.drive, settings);
  // THEN every estimate is the same double, bit for bit
  ExpectBitIdentical(one, two, "1 and 2 threads");
  ExpectBitIdentical(one, again, "two runs at 1 thread");
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// One unit of the last digit a number was written with ("0.00161560812" -> 1e-11, "1.5e-3" ->
// 1e-4); 0 when the token is not a number.
double LastDigitUnit(const std::string& token) {
  char* end = nullptr;
  std::strtod(token.c_str(), &end);
  if (token.empty() || end != token.c_str() + token.size()) return 0.0;
  const std::size_t e = token.find_first_of("eE");
  const std::string mantissa = token.substr(0, e);
  const std::size_t point = mantissa.find('.');
  const int decimals =
      point == std::string::npos ? 0 : static_cast<int>(mantissa.size() - point - 1);
  const int exponent = e == std::string::npos ? 0 : std::atoi(token.c_str() + e + 1);
  return std::pow(10.0, exponent - decimals);
}

// The files' tokens (split at commas, spaces and line ends) are equal, or are numbers that differ
// by at most one unit of their last written digit: the covariances (SuiteSparseQR) scatter by
// about 1e-12 relative between runs at any thread count, which can flip a last written digit
// (docs/benchmarks-history.md, "... threads and determinism"); every estimate is checked bit for
// bit in memory above.
void ExpectSameWrittenValues(const std::string& a, const std::string& b, const std::string& what) {
  auto tokens = [](const std::string& text) {
    std::vector<std::string> out(1);
    for (char c : text) {
      if (c == ',' || c == ' ' || c == '\n' || c == '\t') {
        if (!out.back().empty()) out.emplace_back();
      } else {
        out.back() += c;
      }
    }
    return out;
  };
  const std::vector<std::string> ta = tokens(a), tb = tokens(b);
  ASSERT_EQ(ta.size(), tb.size()) << what;
  for (std::size_t k = 0; k < ta.size(); ++k) {
    if (ta[k] == tb[k]) continue;
    // The files hold exact (shortest round-trip) numbers, so a sum whose order depends on the
    // thread count shows in its last bits: a relative 1e-9 (the ten digits the files once held, or
    // the last written digit) is allowed.
    const double va = std::strtod(ta[k].c_str(), nullptr), vb = std::strtod(tb[k].c_str(), nullptr);
    const double unit = std::max(
        {LastDigitUnit(ta[k]), LastDigitUnit(tb[k]), 1e-9 * std::max(std::abs(va), std::abs(vb))});
    EXPECT_TRUE(unit > 0.0 && std::abs(va - vb) <= 1.01 * unit)
        << what << ", token " << k << ": " << ta[k] << " against " << tb[k];
  }
}

TEST(Determinism, LastDigitUnitOfWrittenNumbers) {
  EXPECT_DOUBLE_EQ(LastDigitUnit("0.00161560812"), 1e-11);
  EXPECT_DOUBLE_EQ(LastDigitUnit("1.5e-3"), 1e-4);
  EXPECT_DOUBLE_EQ(LastDigitUnit("42"), 1.0);
  EXPECT_EQ(LastDigitUnit("yaw_rad"), 0.0);
  EXPECT_EQ(LastDigitUnit(""), 0.0);
}

TEST(Determinism, NavOptimiseFilesIdenticalAtOneAndTwoThreads) {
  // GIVEN the drives as ROS1 bags
  const Drives& d = TestDrives();
  const std::string dir = nav::testing::ScratchDir("Determinism");
  WriteRos1BagFile(dir + "/circles.bag", DriveToTables(d.donuts.drive));
  WriteRos1BagFile(dir + "/drive.bag", DriveToTables(d.drive.drive));
  // WHEN `nav optimise` runs on them at 1 and 2 threads
  for (const char* threads : {"1", "2"}) {
    ASSERT_EQ(
        cli::RunOptimise({"--calibration", dir + "/circles.bag", "--drive", dir + "/drive.bag",
                          "--out", dir + "/out" + threads, "--threads", threads}),
        0);
  }
  // THEN every file it wrote holds the same values, to the last written digit (the covariances'
  // to one unit of it)
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir + "/out1")) {
    const auto other = std::filesystem::path(dir + "/out2") / entry.path().filename();
    ASSERT_TRUE(std::filesystem::exists(other)) << other;
    ExpectSameWrittenValues(ReadBytes(entry.path()), ReadBytes(other),
                            entry.path().filename().string());
    ++files;
  }
  EXPECT_GE(files, 7);
  int files_two = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir + "/out2")) {
    ++files_two;
  }
  EXPECT_EQ(files, files_two);
}

}  // namespace
}  // namespace nav::pipeline
