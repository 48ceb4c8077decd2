// tools/plot/nav_plot.py: the figures drawn by several worker processes report in the figures'
// order, as one process does, and the lines of a figure are thinned to what it can show.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/test_support.h"

namespace nav {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool HavePlotting() {
  return std::system("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") == 0;
}

// nav_plot.py RUN_DIR --jobs N on a folder holding only the optimised trajectory: its stdout and
// stderr, and the exit status.
struct PlotRun {
  std::string out, err;
  int status = -1;
};
PlotRun Plot(const std::string& dir, int jobs) {
  const std::string out = dir + "/out.log", err = dir + "/err.log";
  PlotRun run;
  run.status =
      std::system(("/usr/bin/python3 " + testing::SourcePath("tools/plot/nav_plot.py") + " " + dir +
                   " --jobs " + std::to_string(jobs) + " > " + out + " 2> " + err)
                      .c_str());
  run.out = ReadFile(out);
  run.err = ReadFile(err);
  return run;
}

TEST(PlotWorkers, SeveralProcessesReportLikeOne) {
  if (!HavePlotting()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib is absent";
  // GIVEN a run folder with only the optimised trajectory (most figures lack their inputs)
  const std::string dir = testing::ScratchDir("PlotWorkers");
  fs::create_directories(dir + "/optimised");
  std::ofstream(dir + "/optimised/trajectory.csv")
      << "t_s,east_m,north_m,yaw_enu_rad,speed_mps,gyro_bias_radps,accel_bias_mps2\n"
         "0,0,0,0,0,0,0\n10,100,0,0,10,0,0\n20,100,100,1.57,10,0,0\n";
  // WHEN drawn by one process and by three
  const PlotRun one = Plot(dir, 1);
  const PlotRun three = Plot(dir, 3);
  // THEN both skip the same figures (exit 1), in the same order, with the same messages
  EXPECT_NE(one.status, 0);
  EXPECT_EQ(one.status, three.status);
  EXPECT_EQ(one.out, three.out);
  EXPECT_EQ(one.err, three.err);
  EXPECT_NE(one.err.find("skipped 01_hard_iron.png"), std::string::npos) << one.err;
  EXPECT_LT(one.err.find("skipped 01_hard_iron.png"), one.err.find("skipped 02_soft_iron.png"));
}

TEST(PlotWorkers, LinesAreThinnedToTheirEnvelope) {
  if (!HavePlotting()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib is absent";
  // GIVEN a line of 100,000 samples with one spike, thinned to 4,000 points
  const std::string dir = testing::ScratchDir("PlotThinning");
  const std::string script =
      "import sys; sys.argv = ['nav_plot.py']; sys.path.insert(0, '" +
      fs::path(testing::SourcePath("tools/plot/nav_plot.py")).parent_path().string() +
      "')\n"
      "import numpy as np, nav_plot\n"
      "x = np.arange(100000) * 0.025\n"
      "y = np.sin(x / 30.0) + 0.01 * np.cos(7.0 * x)\n"
      "y[61234] = 5.0\n"
      "keep = nav_plot.thin_indices(x, y, 4000)\n"
      "short = nav_plot.thin_indices(x[:3000], y[:3000], 4000)\n"
      "print(int(2000 < len(keep) <= 4000), int(np.all(np.diff(keep) > 0)), y[keep].max(), "
      "y[keep].min() == y.min(),"
      " keep[0], keep[-1], short is None)\n";
  std::ofstream(dir + "/thin.py") << script;
  const std::string log = dir + "/thin.log";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + dir + "/thin.py > " + log + " 2>&1").c_str()), 0)
      << ReadFile(log);
  // THEN more than 2,000 and at most 4,000 points in order, the spike, the lowest sample and both
  // ends kept, and a short line left alone
  EXPECT_EQ(ReadFile(log), "1 1 5.0 True 0 99999 True\n");
}

}  // namespace
}  // namespace nav
