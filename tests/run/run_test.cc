// `nav run` end to end: a small simulated donuts recording and drive (ROS1 bags, lab4 layout)
// produce every file, figure and a report headless Chromium renders with every image loaded and
// the metrics of comparison.csv in its table; the errors users meet end with a message and leave
// no output folder; the calibration file dead-reckons a later drive; real data (skipped without
// ../shared) completes and the report says what the 1 Hz IMU limits.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "commands.h"
#include "common/output_check.h"
#include "common/test_support.h"
#include "nav/core/error.h"
#include "nav/io/assembly/drive_tables.h"
#include "nav/io/ros1/ros1_bag_writer.h"
#include "nav/sim/route.h"
#include "nav/sim/simulator.h"
#include "run_pipeline.h"

namespace nav {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  return testing::ReadCsvRows(path);
}

// Simulated inputs shared by the tests (written once): 3 donuts, a 2.5-minute city drive.
struct Inputs {
  std::string dir, circles, drive, straight, no_gps, no_mag;
};

void WriteBag(const std::string& path, const Drive& drive) {
  WriteRos1BagFile(path, DriveToTables(drive));
}

const Inputs& SimulatedInputs() {
  static const Inputs inputs = [] {
    Inputs in;
    // One folder per test process (ctest runs each TEST as its own process, two at a time).
    in.dir = testing::ScratchDir(std::string("RunInputs_") +
                                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
    sim::SimulationConfig config;
    config.seed = 7;
    sim::SimulatedDrive donuts = sim::Simulate(config, sim::DonutsRoute(3, 10.0, 4.0));
    config.seed = 8;
    const std::string route =
        "yaw_deg 90\nspeed 10\nstop 8\nstraight 150\nturn left 15 90\nstraight 200\nstop 8\n"
        "turn right 20 90\nstraight 250\nuturn left 10\nstraight 200\nstop 6\n";
    sim::SimulatedDrive drive = sim::Simulate(config, sim::ParseRouteText(route, "small", 12.0));
    in.circles = in.dir + "/circles.bag";
    in.drive = in.dir + "/drive.bag";
    WriteBag(in.circles, donuts.drive);
    WriteBag(in.drive, drive.drive);
    // A "calibration" that never turns.
    sim::SimulatedDrive straight =
        sim::Simulate(config, sim::ParseRouteText("speed 5\nstraight 150\n", "straight", 5.0));
    in.straight = in.dir + "/straight.bag";
    WriteBag(in.straight, straight.drive);
    // The drive without GPS; the circles without magnetometer.
    Drive no_gps = drive.drive;
    no_gps.gps.fixes.clear();
    in.no_gps = in.dir + "/no_gps.bag";
    WriteBag(in.no_gps, no_gps);
    // sensor_msgs/Imu and NavSatFix without the MagneticField topic.
    DriveTablesOptions standard;
    standard.layout = DriveTableLayout::kStandard;
    std::vector<MessageTable> tables;
    for (MessageTable& t : DriveToTables(donuts.drive, standard)) {
      if (t.topic != standard.mag_topic) tables.push_back(std::move(t));
    }
    in.no_mag = in.dir + "/no_mag.bag";
    WriteRos1BagFile(in.no_mag, tables);
    return in;
  }();
  return inputs;
}

std::vector<std::string> FastOptions() {
  return {"--outage-durations",
          "30",
          "60",
          "--outage-spacing",
          "40",
          "--outage-margin",
          "20",
          "--plot-script",
          testing::SourcePath("tools/plot/nav_plot.py")};
}

// The run on the simulated bags, once per process: with figures, and without (cheaper, for the
// tests that only read the CSV files).
std::string RunOnSimulatedBags(bool figures) {
  const Inputs& in = SimulatedInputs();
  const std::string dir = in.dir + (figures ? "/run" : "/run_no_figures");
  std::vector<std::string> args = {
      "--calibration", in.circles, "--drive",   in.drive,
      "--out",         dir,        "--figures", figures ? "true" : "false"};
  for (const std::string& a : FastOptions()) args.push_back(a);
  EXPECT_EQ(cli::RunRun(args), 0);
  return dir;
}

const std::string& FullRun() {
  static const std::string out = RunOnSimulatedBags(true);
  return out;
}

const std::string& CsvRun() {
  static const std::string out = RunOnSimulatedBags(false);
  return out;
}

const char* const kFigures[] = {"01_hard_iron.png",
                                "02_soft_iron.png",
                                "03_mag_uncalibrated_vs_calibrated.png",
                                "04_mag_yaw.png",
                                "05_complementary_parts.png",
                                "06_cf_vs_onboard.png",
                                "07_velocity_raw.png",
                                "08_velocity_bias.png",
                                "09_gps_vs_imu_velocity.png",
                                "10_lateral.png",
                                "11_trajectory.png",
                                "12_ellipse_fit.png",
                                "13_bias_segments.png",
                                "14_heading_error.png",
                                "15_outage_error.png",
                                "16_residual_histograms.png",
                                "17_trajectory_covariance.png",
                                "18_holdout.png"};

bool HaveMatplotlib() {
  return std::system("python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") == 0 ||
         std::system("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") == 0;
}

TEST(RunCommand, SimulatedDriveProducesEveryFile) {
  const std::string out = FullRun();
  for (const char* name : {"report.html",
                           "comparison.csv",
                           "calibration.cfg",
                           "heading_error.csv",
                           "outage.csv",
                           "holdout.csv",
                           "trajectories.geojson",
                           "nav-run.txt",
                           "closed_form/calibration.csv",
                           "closed_form/yaw.csv",
                           "closed_form/forward_velocity.csv",
                           "closed_form/gps.csv",
                           "closed_form/gps_velocity.csv",
                           "closed_form/lateral.csv",
                           "closed_form/dead_reckoning.csv",
                           "closed_form/metrics.csv",
                           "closed_form/trajectory_dead_reckoning.tum",
                           "closed_form/trajectory_gps.tum",
                           "optimised/mag_calibration.csv",
                           "optimised/mag_fit.csv",
                           "optimised/mag_yaw.csv",
                           "optimised/yaw_smoother.csv",
                           "optimised/speed.csv",
                           "optimised/bias_segments.csv",
                           "optimised/trajectory.csv",
                           "optimised/trajectory.tum",
                           "optimised/trajectory_utm.csv",
                           "optimised/trajectory_utm.tum",
                           "optimised/position_covariance_utm.csv",
                           "optimised/constants.csv",
                           "optimised/lever_arm.csv",
                           "optimised/joint_globals.csv",
                           "optimised/gps_fixes.csv",
                           "optimised/position_covariance.csv",
                           "optimised/residuals.csv",
                           "optimised/residual_rms.csv"}) {
    EXPECT_GT(fs::exists(out + "/" + name) ? fs::file_size(out + "/" + name) : 0u, 10u) << name;
  }
  // The simulator's GPS error is Gauss-Markov: the default auto model finds it and the error
  // states are exported.
  EXPECT_EQ(ReadText(out + "/optimised/gps_error.csv").rfind("t_s,bias_east_m,bias_north_m\n", 0),
            0u);
  // No temporary folder left beside the output.
  for (const auto& entry : fs::directory_iterator(fs::path(out).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(".run.incomplete"), std::string::npos);
  }
  if (!HaveMatplotlib()) {
    GTEST_SKIP() << "python3 with matplotlib is absent: figures not checked";
  }
  for (const char* name : kFigures) {
    EXPECT_TRUE(fs::exists(out + "/figures/" + name)) << name;
  }
  EXPECT_EQ(ReadText(out + "/report.html").find("Figures are missing"), std::string::npos);
}

TEST(RunCommand, ComparisonAndExportsHoldRealNumbers) {
  const std::string out = CsvRun();
  const auto rows = ReadCsv(out + "/comparison.csv");
  ASSERT_GT(rows.size(), 8u);
  std::map<std::string, std::vector<std::string>> by_key;
  // group,metric,unit,closed_form,optimised,onboard,best,closed_form_estimate,optimised_estimate
  for (const auto& r : rows) by_key[r[0] + "/" + r[1] + "/" + r[8]] = r;
  // The ellipse fit makes the circles rounder than the report's calibration; the smoothers and
  // the joint smoother beat the closed form on heading, speed and GPS outages on this drive.
  const auto& cv = by_key.at("magnetometer/circles_cv/ellipse_fit");
  EXPECT_LT(std::stod(cv[4]), std::stod(cv[3]));
  const auto& outage = by_key.at("gps_outage/outage_60s_mean/joint_smoother");
  EXPECT_LT(std::stod(outage[4]), std::stod(outage[3]));
  EXPECT_EQ(outage[6], "optimised");
  const auto& speed = by_key.at("speed/rmse_joint/joint_smoother");
  EXPECT_LT(std::stod(speed[4]), 1.0) << "joint-smoother speed RMSE against GPS [m/s]";
  // The held-out rows (GPS withheld after the middle of the drive): finite in both columns; the
  // held-out joint solve drifts, so its error grows from 10 s to the end, and its heading is
  // nearer the GPS course than the closed form's dead-reckoning yaw over the same part.
  for (const char* metric : {"heading_rms", "speed_rmse", "position_rms", "error_at_10s",
                             "error_at_60s", "final_error"}) {
    const auto& row = by_key.at(std::string("holdout/") + metric + "/joint_smoother_held_out");
    EXPECT_TRUE(std::isfinite(std::stod(row[3])) && std::isfinite(std::stod(row[4]))) << metric;
  }
  const double held_10 = std::stod(by_key.at("holdout/error_at_10s/joint_smoother_held_out")[4]);
  const double held_end = std::stod(by_key.at("holdout/final_error/joint_smoother_held_out")[4]);
  EXPECT_LT(held_10, held_end);
  // Against the GPS course both held-out headings carry the course's own noise on this short
  // drive (about 6 deg); the joint solve's is no worse than the closed form's by more than 5 %.
  const auto& held_heading = by_key.at("holdout/heading_rms/joint_smoother_held_out");
  EXPECT_LT(std::stod(held_heading[4]), 1.05 * std::stod(held_heading[3]));
  // holdout.csv: both tracks at the withheld fixes, each error the distance to its fix.
  const auto holdout = ReadCsv(out + "/holdout.csv");
  ASSERT_GT(holdout.size(), 20u);
  EXPECT_EQ(holdout[0], (std::vector<std::string>{"method", "t_s", "east_m", "north_m",
                                                  "gps_east_m", "gps_north_m", "error_m"}));
  std::set<std::string> methods;
  for (std::size_t i = 1; i < holdout.size(); ++i) {
    const auto& h = holdout[i];
    methods.insert(h[0]);
    EXPECT_NEAR(std::stod(h[6]),
                std::hypot(std::stod(h[2]) - std::stod(h[4]), std::stod(h[3]) - std::stod(h[5])),
                1e-3 * (1 + std::stod(h[6])));
  }
  EXPECT_EQ(methods, (std::set<std::string>{"closed_form_dr", "joint_smoother"}));
  // Count rows name no best value.
  const auto& count_row = by_key.at("heading/fused_count/yaw_smoother");
  ASSERT_EQ(count_row.size(), 9u);
  EXPECT_TRUE(count_row[6].empty());
  // Whitened residuals: the magnetometer fit's sigma comes from the data's scatter, so its
  // residual / sigma has RMS ~1; the GPS sigma (2 m x HDOP) is of the simulated fixes' order.
  std::map<std::string, double> rms;
  for (const auto& r : ReadCsv(out + "/optimised/residual_rms.csv")) {
    if (r.size() == 4 && r[0] != "family") rms[r[0]] = std::stod(r[2]);
  }
  for (const char* family : {"magnetometer_distance", "magnetic_heading", "gps_position_east",
                             "gps_position_north", "gps_speed", "lateral_accel"}) {
    EXPECT_TRUE(rms.count(family)) << family;
  }
  EXPECT_NEAR(rms["magnetometer_distance"], 1.0, 0.2);
  EXPECT_GT(rms["gps_position_east"], 0.3);
  EXPECT_LT(rms["gps_position_east"], 3.0);
  const auto residuals = ReadCsv(out + "/optimised/residuals.csv");
  ASSERT_GT(residuals.size(), 100u);
  EXPECT_EQ(residuals[0],
            (std::vector<std::string>{"family", "residual", "unit", "sigma", "whitened"}));
  const auto& r = residuals[residuals.size() / 2];
  EXPECT_NEAR(std::stod(r[4]), std::stod(r[1]) / std::stod(r[3]),
              1e-6 * (1 + std::abs(std::stod(r[4]))));
  EXPECT_NE(ReadText(out + "/report.html").find("<td>magnetometer_distance</td>"),
            std::string::npos);
  // GeoJSON: WGS84 lon/lat of the three tracks near the simulator's origin.
  const std::string geo = ReadText(out + "/trajectories.geojson");
  for (const char* name : {"\"gps\"", "\"closed_form_dead_reckoning\"", "\"joint_smoother\""}) {
    EXPECT_NE(geo.find(name), std::string::npos) << name;
  }
  const std::regex point(R"(\[(-?\d+\.\d+),(-?\d+\.\d+)\])");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(geo, m, point));
  EXPECT_GT(std::abs(std::stod(m[1])), 1.0);  // a longitude, not metres
  EXPECT_LT(std::abs(std::stod(m[2])), 90.0);
  // Every TUM line has 8 numbers.
  std::istringstream tum(ReadText(out + "/optimised/trajectory_utm.tum"));
  std::string line;
  int poses = 0;
  while (std::getline(tum, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double v = 0.0;
    int count = 0;
    while (fields >> v) ++count;
    EXPECT_EQ(count, 8) << line;
    ++poses;
  }
  EXPECT_GT(poses, 100);
}

TEST(RunCommand, CalibrationFileDeadReckonsALaterDrive) {
  const Inputs& in = SimulatedInputs();
  const std::string out = in.dir + "/from_file";
  std::vector<std::string> args = {"--calibration-file",
                                   CsvRun() + "/calibration.cfg",
                                   "--drive",
                                   in.drive,
                                   "--out",
                                   out,
                                   "--figures",
                                   "false",
                                   "--outage-solves",
                                   "false",
                                   "--quiet"};
  ASSERT_EQ(cli::RunRun(args), 0);
  // The same calibration gives the same closed-form yaw as the run that estimated it.
  const auto a = ReadCsv(CsvRun() + "/closed_form/yaw.csv");
  const auto b = ReadCsv(out + "/closed_form/yaw.csv");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NEAR(std::stod(a[a.size() / 2][2]), std::stod(b[b.size() / 2][2]), 1e-6);
  EXPECT_NE(ReadText(out + "/closed_form/warnings.txt").find("calibration-from-file"),
            std::string::npos);
  EXPECT_NE(ReadText(out + "/report.html").find("figures were switched off"), std::string::npos);
}

// calibration.cfg carries every constant the joint smoother learned (the joint_* constants of
// constants.csv, the mean biases, the magnetic heading density); a file without them (an older
// run's) still reads, an unknown key is refused with its line; and a later drive is navigated
// with it and --gps-mode none by nav run and nav optimise.
TEST(RunCommand, CalibrationFileCarriesTheLearnedConstants) {
  const std::string cfg = CsvRun() + "/calibration.cfg";
  const cli::SavedCalibration saved = cli::ReadCalibrationFile(cfg);
  std::map<std::string, double> constants;
  const auto rows = ReadCsv(CsvRun() + "/optimised/constants.csv");  // name,value,unit,...
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].size() >= 2) constants[rows[i][0]] = std::strtod(rows[i][1].c_str(), nullptr);
  }
  ASSERT_TRUE(constants.count("joint_heading_offset"));
  EXPECT_NEAR(saved.joint.heading_offset_rad, constants["joint_heading_offset"], 1e-5);
  EXPECT_NEAR(saved.joint.lever_arm_m, constants["joint_lever_arm_x_c"], 1e-5);
  EXPECT_NEAR(saved.joint.mount_yaw_rad, constants["joint_mount_yaw"], 1e-5);
  for (double v : {saved.joint.gyro_z_bias_radps, saved.joint.accel_bias_mps2,
                   saved.joint.mag_heading_density_rad_per_sqrt_hz, saved.joint.gps_latency_s}) {
    EXPECT_TRUE(std::isfinite(v));
  }
  // Without the joint-* lines: read as not given.
  const Inputs& in = SimulatedInputs();
  std::istringstream text(ReadText(cfg));
  std::string line, old_format, misspelt;
  while (std::getline(text, line)) {
    if (line.rfind("joint-", 0) != 0) old_format += line + "\n";
    misspelt += line + "\n";
  }
  misspelt += "joint-gyro-skale = 0.01\n";
  std::ofstream(in.dir + "/old.cfg") << old_format;
  std::ofstream(in.dir + "/misspelt.cfg") << misspelt;
  EXPECT_TRUE(std::isnan(cli::ReadCalibrationFile(in.dir + "/old.cfg").joint.heading_offset_rad));
  try {
    cli::ReadCalibrationFile(in.dir + "/misspelt.cfg");
    ADD_FAILURE() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'joint-gyro-skale'"), std::string::npos)
        << e.what();
  }
  // GPS-free navigation of the drive with the file: nav run (held-out rows finite) and nav
  // optimise accept it.
  const std::string out = in.dir + "/gps_free";
  ASSERT_EQ(cli::RunRun({"--calibration-file", cfg, "--drive", in.drive, "--out", out, "--gps-mode",
                         "none", "--figures", "false", "--outage-solves", "false", "--quiet"}),
            0);
  bool holdout = false;
  for (const auto& r : ReadCsv(out + "/comparison.csv")) {
    if (r.size() > 4 && r[0] == "holdout" && r[1] == "position_rms") {
      holdout = true;
      EXPECT_TRUE(std::isfinite(std::stod(r[4])));  // the optimised column
    }
  }
  EXPECT_TRUE(holdout);
  EXPECT_EQ(cli::RunOptimise({"--calibration-file", cfg, "--drive", in.drive, "--out",
                              in.dir + "/gps_free_optimise", "--gps-mode", "none"}),
            0);
  EXPECT_THROW(cli::RunOptimise({"--calibration-file", cfg, "--calibration", in.circles, "--drive",
                                 in.drive, "--out", in.dir + "/both"}),
               Error);
}

TEST(RunCommand, ConfigFileOptionsReachThePipelineAndTheReport) {
  const Inputs& in = SimulatedInputs();
  const std::string config = in.dir + "/run.cfg";
  std::ofstream(config) << "cf-alpha = 0.5\nmag-fit = eye\n";
  const std::string out = in.dir + "/configured";
  ASSERT_EQ(cli::RunRun({"--calibration", in.circles, "--drive", in.drive, "--out", out, "--config",
                         config, "--figures", "false", "--outage-solves", "false", "--quiet"}),
            0);
  const std::string report = ReadText(out + "/report.html");
  EXPECT_NE(report.find("<tr><td>cf-alpha</td><td>0.5 (set)</td></tr>"), std::string::npos);
  EXPECT_NE(report.find("<tr><td>mag-fit</td><td>eye (set)</td></tr>"), std::string::npos);
  EXPECT_NE(ReadText(out + "/optimised/mag_calibration.csv").find("fit_type,eye"),
            std::string::npos);
  // The report-blend complementary filter with alpha 0.5: CF = 0.5 gyro + 0.5 mag.
  const auto yaw = ReadCsv(out + "/closed_form/yaw.csv");
  const auto& row = yaw[yaw.size() / 2];
  EXPECT_NEAR(std::stod(row[4]), 0.5 * std::stod(row[3]) + 0.5 * std::stod(row[2]), 1e-6);
}

// Runs and expects a nav::Error whose message contains every `needle`, and no output folder.
void ExpectUserError(const std::vector<std::string>& args, const std::string& out,
                     const std::vector<std::string>& needles) {
  try {
    cli::RunRun(args);
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos)
          << error.what() << " lacks '" << needle << "'";
    }
  }
  EXPECT_FALSE(fs::exists(out)) << "a failed run left " << out;
  for (const auto& entry : fs::directory_iterator(fs::path(out).parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find("incomplete"), std::string::npos)
        << entry.path();
  }
}

TEST(RunCommand, ErrorsSayWhatIsMissing) {
  const Inputs& in = SimulatedInputs();
  const std::string out = in.dir + "/error_out";
  ExpectUserError({"--calibration", in.dir + "/nope.bag", "--drive", in.drive, "--out", out}, out,
                  {"nope.bag", "no such file"});
  ExpectUserError({"--calibration", in.no_mag, "--drive", in.drive, "--out", out}, out,
                  {"no magnetometer", "circles"});
  ExpectUserError({"--calibration", in.circles, "--drive", in.no_gps, "--out", out}, out,
                  {"no GPS fix", "--drive"});
  ExpectUserError({"--calibration", in.straight, "--drive", in.drive, "--out", out}, out,
                  {"does not turn", "circles"});
  ExpectUserError({"--calibration", in.circles, "--calibration-file", "x.cfg", "--drive", in.drive,
                   "--out", out},
                  out, {"not both"});
  ExpectUserError(
      {"--calibration", in.circles, "--drive", in.drive, "--out", out, "--holdout-split", "1.2"},
      out, {"--holdout-split 1.2", "strictly between 0 and 1"});
  // A folder of other files is never replaced.
  fs::create_directories(in.dir + "/precious");
  std::ofstream(in.dir + "/precious/thesis.tex") << "keep";
  try {
    cli::RunRun({"--calibration", in.circles, "--drive", in.drive, "--out", in.dir + "/precious"});
    ADD_FAILURE() << "no error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("did not write"), std::string::npos);
  }
  EXPECT_TRUE(fs::exists(in.dir + "/precious/thesis.tex"));
}

TEST(RunCommand, MissingPlotterIsReportedAndTheRunCompletes) {
  const Inputs& in = SimulatedInputs();
  const std::string out = in.dir + "/no_python";
  ASSERT_EQ(
      cli::RunRun({"--calibration", in.circles, "--drive", in.drive, "--out", out,
                   "--outage-solves", "false", "--python", "/nonexistent/python3", "--plot-script",
                   testing::SourcePath("tools/plot/nav_plot.py"), "--quiet"}),
      0);
  const std::string report = ReadText(out + "/report.html");
  EXPECT_NE(report.find("Figures are missing"), std::string::npos);
  EXPECT_NE(report.find("matplotlib"), std::string::npos);
  EXPECT_TRUE(fs::exists(out + "/comparison.csv"));
}

// Figure 17 from hand-made CSVs: the smoother's ellipses when position_covariance.csv has rows,
// a plain notice (and no GPS ellipses passed off as state covariances) when it is empty.
std::string PlotCovariance(const std::string& dir, const std::string& covariance_rows) {
  fs::create_directories(dir + "/optimised");
  std::ofstream(dir + "/optimised/trajectory_utm.csv") << "t_s,east_m,north_m,yaw_enu_rad\n"
                                                          "0,0,0,0\n10,100,0,0\n20,100,100,1.57\n";
  std::ofstream(dir + "/optimised/position_covariance_utm.csv")
      << "t_s,east_m,north_m,cov_ee_m2,cov_en_m2,cov_nn_m2\n"
      << covariance_rows;
  const std::string log = dir + "/plot.log";
  std::system(("/usr/bin/python3 " + testing::SourcePath("tools/plot/nav_plot.py") + " " + dir +
               " > " + log + " 2>&1")
                  .c_str());
  return ReadText(log);
}

TEST(RunPlot, CovarianceEllipsesFromTheFileOrAPlainNotice) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with matplotlib is absent";
  }
  const std::string dir = testing::ScratchDir("RunPlotCovariance");
  const std::string with = PlotCovariance(dir + "/with", "0,0,0,1,0,1\n10,100,0,4,1.5,1\n");
  EXPECT_NE(with.find("wrote figures/17_trajectory_covariance.png"), std::string::npos) << with;
  EXPECT_EQ(with.find("no position covariance"), std::string::npos) << with;
  const std::string without = PlotCovariance(dir + "/without", "");
  EXPECT_NE(without.find("wrote figures/17_trajectory_covariance.png"), std::string::npos)
      << without;
  EXPECT_NE(without.find("no position covariance"), std::string::npos) << without;
}

// ---- Headless Chromium ------------------------------------------------------------------------

std::string Chromium() {
  for (const char* name : {"chromium", "chromium-browser"}) {
    if (std::system((std::string("command -v ") + name + " > /dev/null 2>&1").c_str()) == 0) {
      return name;
    }
  }
  return "";
}

std::string ChromiumCommand(const std::string& binary, const std::string& profile) {
  return binary +
         " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
         "--disable-background-networking --disable-component-update --disable-sync "
         "--disable-extensions --user-data-dir=" +
         profile + " --virtual-time-budget=10000 --window-size=1200,3000 ";
}

TEST(RunReportInChromium, EveryImageLoadsAndTheTableHoldsTheCsvNumbers) {
  const std::string chromium = Chromium();
  if (chromium.empty()) {
    GTEST_SKIP() << "chromium is not installed (tools/install_deps.sh installs it): headless "
                    "report test skipped";
  }
  if (!HaveMatplotlib()) GTEST_SKIP() << "python3 with matplotlib is absent: no figures to load";
  const std::string out = FullRun();
  const std::string url = "file://" + fs::absolute(out + "/report.html").string();
  const std::string artefacts = testing::ScratchDir("RunReportChromium");
  const std::string dom_path = artefacts + "/report.dom.html";
  ASSERT_EQ(std::system((ChromiumCommand(chromium, artefacts + "/profile-dom") + "--dump-dom " +
                         url + " > " + dom_path + " 2> " + artefacts + "/chromium-dom.log")
                            .c_str()),
            0)
      << ReadText(artefacts + "/chromium-dom.log");
  const std::string screenshot = artefacts + "/report.png";
  ASSERT_EQ(std::system((ChromiumCommand(chromium, artefacts + "/profile-shot") + "--screenshot=" +
                         screenshot + " " + url + " > " + artefacts + "/chromium-shot.log 2>&1")
                            .c_str()),
            0);
  EXPECT_GT(fs::file_size(screenshot), 10000u);
  std::cout << "[ artefact ] screenshot of the report: " << screenshot << "\n";

  const std::string dom = ReadText(dom_path);
  // The page's load handler counts the images that decoded (naturalWidth > 0).
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(dom, m, std::regex("data-images=\"(\\d+)\" data-images-loaded=\"(\\d+)\"")))
      << "the load handler did not run";
  EXPECT_EQ(m[1], std::to_string(std::size(kFigures)));
  EXPECT_EQ(m[1], m[2]) << "some images did not load";
  EXPECT_EQ(dom.find("data-natural-width=\"0\""), std::string::npos);

  // Every comparison.csv value is in the table row of the same metric, in its column.
  const auto rows = ReadCsv(out + "/comparison.csv");
  const std::regex row_pattern(
      "<tr data-group=\"([^\"]*)\" data-metric=\"([^\"]*)\" data-optimised-estimate=\"([^\"]*)\">"
      ".*?class=\"closed_form[^\"]*\" data-value=\"([^\"]*)\""
      ".*?class=\"optimised[^\"]*\" data-value=\"([^\"]*)\""
      ".*?class=\"onboard[^\"]*\" data-value=\"([^\"]*)\"");
  std::map<std::string, std::vector<std::string>> table;
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), row_pattern);
       it != std::sregex_iterator(); ++it) {
    table[(*it)[1].str() + "/" + (*it)[2].str() + "/" + (*it)[3].str()] = {
        (*it)[4].str(), (*it)[5].str(), (*it)[6].str()};
  }
  ASSERT_EQ(table.size(), rows.size() - 1);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const auto found = table.find(r[0] + "/" + r[1] + "/" + r[8]);
    ASSERT_NE(found, table.end()) << r[0] << "/" << r[1];
    EXPECT_EQ(found->second[0], r[3]);
    EXPECT_EQ(found->second[1], r[4]);
    EXPECT_EQ(found->second[2], r[5]);
  }
}

// ---- Real data --------------------------------------------------------------------------------

TEST(RunRealData, AmpomahCirclesRamirezOneHertzDrive) {
  NAV_REQUIRE_SHARED(circles, "ampomah-i/LAB4/Analysis/data_going_in_circles");
  NAV_REQUIRE_SHARED(drive, "ramirez-adr/LAB4/src/data/data_driving");
  NAV_REQUIRE_SHARED(msg, "ramirez-adr/msg");
  const std::string out = testing::ScratchDir("RunRealData") + "/run";
  ASSERT_EQ(cli::RunRun({"--calibration", circles + "/imu.csv", "--calibration",
                         circles + "/gnss.csv", "--msg-path", msg, "--drive", drive, "--out", out,
                         "--figures", "false", "--quiet"}),
            0);
  const std::string report = ReadText(out + "/report.html");
  EXPECT_NE(report.find("id=\"low-rate\""), std::string::npos);
  EXPECT_NE(report.find("What a 1 Hz IMU limits"), std::string::npos);
  EXPECT_NE(report.find("imu-low-rate"), std::string::npos);
  // MANIFEST.md: the drive's IMU at 1 Hz over 1257 s.
  EXPECT_NE(report.find("1258 IMU samples at 1 Hz"), std::string::npos);
  const auto rows = ReadCsv(out + "/comparison.csv");
  EXPECT_GT(rows.size(), 5u);
  std::map<std::string, std::vector<std::string>> by_key;
  // group,metric,unit,closed_form,optimised,onboard,best,closed_form_estimate,optimised_estimate
  for (const auto& r : rows) by_key[r[0] + "/" + r[1] + "/" + r[8]] = r;
  // The closed-form speed RMSE against GPS at 1 Hz (docs/closed-form.md: 10.7 m/s); the
  // speed/bias problem, pinned by GPS speed, brings it under 2 m/s.
  const auto& speed = by_key.at("speed/rmse/speed_bias_solver");
  EXPECT_NEAR(std::stod(speed[3]), 10.7, 0.2);
  EXPECT_LT(std::stod(speed[4]), 2.0);
  // The ellipse fit makes ampomah-i's circles rounder than the report's calibration.
  const auto& cv = by_key.at("magnetometer/circles_cv/ellipse_fit");
  EXPECT_LT(std::stod(cv[4]), 0.5 * std::stod(cv[3]));
}

}  // namespace
}  // namespace nav
