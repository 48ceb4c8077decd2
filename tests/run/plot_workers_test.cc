// tools/plot/nav_plot.py: the figures drawn by several worker processes report in the figures'
// order, as one process does, deferred figures wait for nav run's word, and the lines of a figure
// are thinned to what it can show.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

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

// nav_plot.py RUN_DIR ARGS: its stdout and stderr, and the exit status.
struct PlotRun {
  std::string out, err;
  int status = -1;
};
PlotRun Plot(const std::string& dir, const std::string& args) {
  const std::string out = dir + "/out.log", err = dir + "/err.log";
  PlotRun run;
  run.status = std::system(("/usr/bin/python3 " + testing::SourcePath("tools/plot/nav_plot.py") +
                            " " + dir + " " + args + " > " + out + " 2> " + err)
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
  const PlotRun one = Plot(dir, "--jobs 1");
  const PlotRun three = Plot(dir, "--jobs 3");
  // THEN both skip the same figures (exit 1), in the same order, with the same messages
  EXPECT_NE(one.status, 0);
  EXPECT_EQ(one.status, three.status);
  EXPECT_EQ(one.out, three.out);
  EXPECT_EQ(one.err, three.err);
  EXPECT_NE(one.err.find("skipped 01_hard_iron.png"), std::string::npos) << one.err;
  EXPECT_LT(one.err.find("skipped 01_hard_iron.png"), one.err.find("skipped 02_soft_iron.png"));
}

// A folder for figure 17 alone (the optimised trajectory and one covariance row).
std::string TrajectoryCovarianceFolder(const std::string& name) {
  const std::string dir = testing::ScratchDir(name);
  fs::create_directories(dir + "/optimised");
  std::ofstream(dir + "/optimised/trajectory_utm.csv") << "t_s,east_m,north_m,yaw_enu_rad\n"
                                                          "0,0,0,0\n10,100,0,0\n20,100,100,1.57\n";
  std::ofstream(dir + "/optimised/position_covariance_utm.csv")
      << "t_s,east_m,north_m,cov_ee_m2,cov_en_m2,cov_nn_m2\n10,100,0,4,0,1\n";
  return dir;
}

// nav_plot.py DIR --only 17 --defer 17 --wait-for GO [--writer PID] with GO written first (or
// not, when `word` is empty).
PlotRun PlotDeferred(const std::string& dir, const std::string& word, const std::string& writer) {
  if (!word.empty()) std::ofstream(dir + "/go") << word << "\n";
  return Plot(dir, "--only 17 --defer 17 --wait-for " + dir + "/go" +
                       (writer.empty() ? "" : " --writer " + writer));
}

TEST(PlotWorkers, DeferredFiguresWaitForTheWordOrTheWriter) {
  if (!HavePlotting()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib is absent";
  // GIVEN folders that can draw figure 17, deferred until a file says "draw"
  const std::string drawn = TrajectoryCovarianceFolder("PlotDeferredDraw");
  const std::string stopped = TrajectoryCovarianceFolder("PlotDeferredStop");
  const std::string orphaned = TrajectoryCovarianceFolder("PlotDeferredOrphan");
  // WHEN the file says "draw", says "stop", or never comes and the writer has ended (pid of a
  // child that exited and was reaped)
  const PlotRun draw = PlotDeferred(drawn, "draw", "");
  const PlotRun stop = PlotDeferred(stopped, "stop", "");
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(waitpid(child, nullptr, 0), child);
  const PlotRun orphan = PlotDeferred(orphaned, "", std::to_string(child));
  // THEN the figure is drawn only after "draw"; "stop" and a writer gone end the script without it
  // (and without waiting for ever), none of them an error
  EXPECT_EQ(draw.status, 0) << draw.err;
  EXPECT_EQ(draw.out, "wrote figures/17_trajectory_covariance.png\n");
  EXPECT_TRUE(fs::exists(drawn + "/figures/17_trajectory_covariance.png"));
  EXPECT_EQ(stop.status, 0) << stop.err;
  EXPECT_EQ(stop.out, "");
  EXPECT_FALSE(fs::exists(stopped + "/figures/17_trajectory_covariance.png"));
  EXPECT_EQ(orphan.status, 0) << orphan.err;
  EXPECT_EQ(orphan.out, "");
  // AND bad options are refused with the usage line
  const PlotRun bad = PlotDeferred(stopped, "stop", "not-a-pid");
  EXPECT_EQ(WEXITSTATUS(bad.status), 2);
  EXPECT_NE(bad.err.find("usage: nav_plot.py"), std::string::npos) << bad.err;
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
