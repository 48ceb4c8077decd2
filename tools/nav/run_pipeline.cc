#include "run_pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include "nav/closed_form/series.h"
#include "nav/core/error.h"
#include "nav/core/strings.h"
#include "nav/core/time.h"
#include "nav/geo/geodesy.h"
#include "nav/metrics/closed_form_output.h"
#include "nav/pipeline/comparison.h"
#include "nav/signal/signal.h"
#include "run_internal.h"

namespace nav::cli {

namespace fs = std::filesystem;
using run::ComparisonRow;
using run::Optimised;
using run::Progress;
using run::RunData;

namespace run {

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  return buffer;
}

std::string ComparisonRow::Best() const {
  const std::pair<double, const char*> candidates[] = {
      {closed_form, "closed_form"}, {optimised, "optimised"}, {onboard, "onboard"}};
  const char* best = "";
  double best_value = kNaN;
  int finite = 0;
  for (const auto& [value, name] : candidates) {
    if (!std::isfinite(value)) continue;
    ++finite;
    if (!std::isfinite(best_value) || std::abs(value) < std::abs(best_value)) {
      best_value = value;
      best = name;
    }
  }
  return finite >= 2 && lower_is_better ? best : "";
}

void Progress::Begin(const std::string& stage) {
  stage_ = stage;
  ++index_;
  start_ = std::chrono::steady_clock::now();
}

void Progress::End(const std::string& detail) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  timings_.push_back({stage_, seconds});
  if (verbosity_ < 1) return;
  std::ostringstream line;
  line << "[" << std::setw(2) << index_ << "/" << stages_ << "] " << std::left << std::setw(28)
       << stage_ << std::right << std::fixed << std::setprecision(2) << std::setw(7) << seconds
       << " s";
  if (!detail.empty()) line << "  " << detail;
  log_ << line.str() << "\n" << std::flush;
}

void Progress::Solver(const std::string& name, const ceres::Solver::Summary& s) {
  if (verbosity_ < 1) return;
  const double last_step = s.iterations.empty() ? kNaN : s.iterations.back().step_norm;
  log_ << "        " << name << ": " << s.iterations.size() << " iterations, cost "
       << Number(s.initial_cost) << " -> " << Number(s.final_cost) << ", last step "
       << Number(last_step) << ", " << ceres::TerminationTypeToString(s.termination_type) << "\n";
  if (verbosity_ < 2) return;
  for (const ceres::IterationSummary& it : s.iterations) {
    log_ << "          iter " << std::setw(3) << it.iteration << "  cost " << Number(it.cost)
         << "  |step| " << Number(it.step_norm) << "  |gradient| " << Number(it.gradient_norm)
         << "\n";
  }
}

void Progress::Note(const std::string& text) {
  if (verbosity_ >= 1) log_ << "        " << text << "\n";
}

void Progress::Verbose(const std::string& text) {
  if (verbosity_ >= 2) log_ << "        " << text << "\n";
}

SolverRecord RecordSolver(const std::string& name, const ceres::Solver::Summary& summary) {
  SolverRecord record{name, summary.BriefReport(), {}};
  for (const ceres::IterationSummary& it : summary.iterations) {
    record.iterations.push_back(std::to_string(it.iteration) + " " + Number(it.cost) + " " +
                                Number(it.step_norm) + " " + Number(it.gradient_norm));
  }
  return record;
}

}  // namespace run

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// ---- Input checks with messages for users ------------------------------------------------------

void RequireFilesExist(const std::vector<std::string>& paths, const std::string& option) {
  for (const std::string& path : paths) {
    if (!fs::exists(path)) {
      throw Error(option + " " + path +
                  ": no such file or folder. Check the path (several files of one recording are "
                  "given by repeating " +
                  option + ")");
    }
  }
}

// How far the circles recording turned: the span of the integrated gyro yaw [rad], and the share
// of 10-degree sectors the (mid-range centred) horizontal field visits.
void RequireTurning(const closed_form::ImuArrays& c, const std::string& what) {
  const std::vector<double> yaw = signal::CumulativeTrapezoid(c.t_s, c.gyro_z_radps);
  double lo = 0.0, hi = 0.0;
  for (double v : yaw) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.mag_x_tesla[i]) || !std::isfinite(c.mag_y_tesla[i])) continue;
    x_lo = std::min(x_lo, c.mag_x_tesla[i]), x_hi = std::max(x_hi, c.mag_x_tesla[i]);
    y_lo = std::min(y_lo, c.mag_y_tesla[i]), y_hi = std::max(y_hi, c.mag_y_tesla[i]);
  }
  std::vector<bool> sector(36, false);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c.mag_x_tesla[i]) || !std::isfinite(c.mag_y_tesla[i])) continue;
    const double a =
        std::atan2(c.mag_y_tesla[i] - 0.5 * (y_lo + y_hi), c.mag_x_tesla[i] - 0.5 * (x_lo + x_hi));
    sector[std::min<std::size_t>(35, static_cast<std::size_t>((a + M_PI) / (2 * M_PI) * 36))] =
        true;
  }
  const auto visited = std::count(sector.begin(), sector.end(), true);
  const double turned_deg = (hi - lo) * kDegPerRad;
  if (turned_deg < 300.0 && visited < 30) {
    std::ostringstream s;
    s << what << " does not turn: the gyro yaw spans " << std::fixed << std::setprecision(0)
      << turned_deg << " deg and the magnetometer visits " << visited
      << " of 36 directions. The calibration needs full circles (the lab: 4-5 slow circles in an "
         "open space); record them again, or give --calibration-file from an earlier run";
    throw Error(s.str());
  }
}

// ---- Optimisation ------------------------------------------------------------------------------

// The optimise pipeline's ENU about its first GPS fix -> the closed form's frame (UTM offsets from
// its first fix): p_cf = UTM(LLA(p_enu)) - UTM origin. The two differ by the meridian convergence
// (about 1.3 deg in Boston) and the UTM scale, which over a kilometre is metres.
class FrameMap {
 public:
  FrameMap(const pipeline::OptimiseResult& r, const closed_form::GpsArrays& g) : g_(g) {
    if (r.gps_origin_lla.allFinite() && g.size() > 0) {
      enu_.emplace(r.gps_origin_lla.x(), r.gps_origin_lla.y(), r.gps_origin_lla.z());
    }
  }
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const {
    if (!enu_ || !p.allFinite()) return p;
    const Eigen::Vector3d lla = enu_->Reverse(Eigen::Vector3d(p.x(), p.y(), 0.0));
    const UtmCoordinate utm = LatLonToUtm(lla.x(), lla.y());
    return {utm.easting_m - g_.origin_easting_m, utm.northing_m - g_.origin_northing_m};
  }
  // d p_cf / d p_enu by central differences over +-1 m (the map is smooth at that scale).
  Eigen::Matrix2d Jacobian(const Eigen::Vector2d& p) const {
    Eigen::Matrix2d j;
    j.col(0) =
        0.5 * ((*this)(p + Eigen::Vector2d::UnitX()) - (*this)(p - Eigen::Vector2d::UnitX()));
    j.col(1) =
        0.5 * ((*this)(p + Eigen::Vector2d::UnitY()) - (*this)(p - Eigen::Vector2d::UnitY()));
    return j;
  }

 private:
  const closed_form::GpsArrays& g_;
  std::optional<LocalEnu> enu_;
};

// The Ceres problems of nav optimise (pipeline::RunOptimisePipeline) on this run's recordings: the
// magnetometer fit on the circles (or the calibration file's), then yaw, speed and bias, lever arm
// and the joint smoother on the drive.
void Optimise(RunData& d, const SavedCalibration* saved, Progress& progress) {
  const RunOptions& options = *d.options;
  Optimised& o = d.optimised;
  o.mag_fitted = d.has_circles || saved == nullptr;
  o.result = d.has_circles ? pipeline::RunOptimisePipeline(d.circles, d.drive, options.optimise)
             : saved != nullptr ? RunWithCalibrationFile(*saved, d.drive, options.optimise)
                                : pipeline::RunOptimisePipeline(d.drive, options.optimise);
  const pipeline::OptimiseResult& r = o.result;
  auto solved = [&](const std::string& name, const ceres::Solver::Summary& summary) {
    progress.Solver(name, summary);
    o.solver_records.push_back(run::RecordSolver(name, summary));
  };
  if (o.mag_fitted) {
    solved("magnetometer fit (" + solvers::MagFitTypeName(r.mag.fit_type) + ")", r.mag.summary);
    if (r.mag_from_drive) {
      progress.Note(
          "no circles recording: the magnetometer was calibrated from the drive alone (fit on its "
          "own samples, refined in the joint smoother; " +
          r.joint.mag_observability.message + ")");
    }
  } else {
    progress.Note("magnetometer calibration from " + options.calibration_file);
  }
  solved("yaw smoother", r.yaw.summary);
  solved("speed and accelerometer bias", r.speed.summary);
  progress.Note(r.speed.message);
  if (r.lever) {
    solved("lever arm", r.lever->summary);
  } else {
    progress.Note("lever arm not estimated: " + r.lever_message);
  }
  solved("joint smoother", r.joint.summary);
  progress.Note("Ceres chain stage timings: " + pipeline::DescribeStageTimings(r));
  for (const Warning& w : r.warnings) progress.Note("warning " + w.code + ": " + w.message);
  o.yaw_unwrapped_rad = signal::Unwrap(r.yaw.yaw_enu_rad);
  o.joint_yaw_unwrapped_rad = signal::Unwrap(r.joint.yaw_enu_rad);
  const FrameMap map(r, d.closed_form.gps);
  for (const Eigen::Vector2d& p : r.joint.position_enu_m) {
    const Eigen::Vector2d q = map(p);
    o.joint_east_m.push_back(q.x());
    o.joint_north_m.push_back(q.y());
  }
  for (const solvers::PlanarGpsFix& f : r.gps) {
    const Eigen::Vector2d q = map(f.enu_m);
    o.gps_east_m.push_back(q.x());
    o.gps_north_m.push_back(q.y());
  }
  // Covariance in the closed-form frame: C' = J C J^T.
  for (std::size_t i = 0;
       i < r.joint.position_covariance_m2.size() && i < r.joint.covariance_keyframes.size(); ++i) {
    const Eigen::Matrix2d j = map.Jacobian(r.joint.position_enu_m[r.joint.covariance_keyframes[i]]);
    o.joint_position_covariance_m2.push_back(j * r.joint.position_covariance_m2[i] * j.transpose());
  }
}

// Against the optimise pipeline's own GPS fixes (its ENU frame), as nav compare does.
void OutageStage(RunData& data, Progress& progress, int threads) {
  Optimised& o = data.optimised;
  const pipeline::OptimiseResult& r = o.result;
  if (r.gps.size() < 2) return;
  std::vector<double> t, east, north;
  for (const solvers::PlanarGpsFix& f : r.gps) {
    t.push_back(f.time_s);
    east.push_back(f.enu_m.x());
    north.push_back(f.enu_m.y());
  }
  pipeline::OutageSolveLog log;
  log.line = [&progress](const std::string& line) { progress.Verbose(line); };
  pipeline::OutageSolveSettings settings;
  settings.threads = threads;
  o.outages = metrics::OutageErrors(
      t, east, north,
      pipeline::JointOutageEstimator(r, data.options->metrics.outage, t.front(), &log, settings),
      data.options->metrics.outage);
  o.outage_solves = log.solves;
}

// The held-out evaluation: the closed form again on the GPS before the split, one joint solve
// with the GPS after it withheld (pipeline::EvaluateHoldout).
void HoldoutStage(RunData& d, const closed_form::ClosedFormOptions& cf_options,
                  const Drive* circles) {
  const RunOptions& options = *d.options;
  Optimised& o = d.optimised;
  const double split_s = pipeline::HoldoutSplitTime(d.closed_form.imu.t_s, options.holdout_split);
  const closed_form::ClosedFormResult learning = pipeline::HoldoutClosedForm(
      closed_form::ClosedFormPipeline(cf_options), circles, d.drive, split_s);
  o.holdout =
      pipeline::EvaluateHoldout(d.closed_form, learning, o.result, split_s, options.metrics);
  const FrameMap map(o.result, d.closed_form.gps);
  pipeline::HoldoutTrack& cf = o.holdout_optimised_cf_frame;
  cf = o.holdout->optimised;
  for (std::size_t i = 0; i < cf.t_s.size(); ++i) {
    const Eigen::Vector2d p = map({cf.east_m[i], cf.north_m[i]});
    const Eigen::Vector2d g = map({cf.gps_east_m[i], cf.gps_north_m[i]});
    cf.east_m[i] = p.x(), cf.north_m[i] = p.y();
    cf.gps_east_m[i] = g.x(), cf.gps_north_m[i] = g.y();
  }
}

// ---- Comparison --------------------------------------------------------------------------------

// The estimates a row of pipeline::CompareClosedFormAndOptimised compares (its
// docs/solvers/compare.md list), named for the report and comparison.csv.
std::pair<std::string, std::string> EstimateNames(const std::string& group,
                                                  const std::string& metric) {
  if (group == "heading") {
    if (StartsWith(metric, "mag_")) return {"mag_calibrated", "mag_ellipse_fit"};
    if (StartsWith(metric, "fused_")) return {"complementary", "yaw_smoother"};
    return {"dr_yaw", "joint_smoother"};
  }
  if (group == "speed") {
    return {"accelerometer", metric == "rmse_joint" ? "joint_smoother" : "speed_bias_solver"};
  }
  if (group == "magnetometer") return {"calibrated", "ellipse_fit"};
  if (group == "holdout") {
    if (metric == "heading_rms") return {"dr_yaw", "joint_smoother_held_out"};
    if (metric == "heading_fused_rms") return {"complementary", "yaw_smoother"};
    if (metric == "speed_rmse") return {"accelerometer", "joint_smoother_held_out"};
    return {"dr", "joint_smoother_held_out"};
  }
  return {"dr", "joint_smoother"};  // dead_reckoning, gps_outage
}

// nav compare's table itself (its dead-reckoning row re-solves the joint smoother): reads only the
// closed form and the optimisation, so it runs beside the held-out evaluation.
pipeline::ComparisonTable CompareTable(const RunData& d) {
  pipeline::CompareOptions compare;
  compare.metrics = d.options->metrics;
  compare.outages = false;  // OutageStage's grouped solves give these rows
  return pipeline::CompareClosedFormAndOptimised(d.closed_form, d.optimised.result, compare);
}

// nav compare's table (CompareTable) with the VN-100's onboard yaw beside the fused and full
// heading rows, the GPS-outage rows of the grouped re-solves and the held-out rows.
void Compare(RunData& d, const pipeline::ComparisonTable& table) {
  const metrics::MetricsTable& m = d.closed_form_metrics;
  const Optimised& o = d.optimised;
  for (const pipeline::ComparisonRow& row : table.rows) {
    if (row.group == "constant") continue;  // in the constants table, with the intervals
    const auto [closed_name, optimised_name] = EstimateNames(row.group, row.metric);
    ComparisonRow out{row.group,      row.metric,      row.unit,     closed_name,
                      optimised_name, row.closed_form, row.optimised};
    const bool count =
        row.metric.size() > 6 && row.metric.compare(row.metric.size() - 6, 6, "_count") == 0;
    out.lower_is_better = !count;
    if (row.group == "heading" && !StartsWith(row.metric, "mag_") && !count) {
      const bool p95 = row.metric.find("_p95") != std::string::npos;
      out.onboard = m.Get("heading", p95 ? "p95" : "rms", "onboard");
    }
    d.comparison.push_back(out);
  }
  for (const metrics::OutageDurationMetrics& out : o.outages) {
    const std::string name = "outage_" + run::Number(out.duration_s) + "s";
    d.comparison.push_back({"gps_outage", name + "_mean", "m", "dr", "joint_smoother",
                            m.Get("gps_outage", name + "_mean", "dr"), out.mean_error_m, kNaN});
    d.comparison.push_back({"gps_outage", name + "_max", "m", "dr", "joint_smoother",
                            m.Get("gps_outage", name + "_max", "dr"), out.max_error_m, kNaN});
  }
  if (!o.holdout) return;
  for (const pipeline::ComparisonRow& row : o.holdout->table.rows) {
    const auto [closed_name, optimised_name] = EstimateNames(row.group, row.metric);
    d.comparison.push_back({row.group, row.metric, row.unit, closed_name, optimised_name,
                            row.closed_form, row.optimised, kNaN, row.metric != "split"});
  }
}

// Constants with their 95 % intervals where the solver gives a covariance.
void Constants(RunData& d) {
  d.constants = metrics::ClosedFormConstants(d.closed_form);
  const Optimised& o = d.optimised;
  const pipeline::OptimiseResult& r = o.result;
  auto add = [&d](const std::string& name, double value, const std::string& unit) {
    d.constants.push_back({"constant", name, "optimised", value, unit});
  };
  auto interval = [&d](const std::string& name, double low, double high) {
    d.intervals.push_back({name, {low, high}});
  };
  const solvers::MagCalibration2d& c = r.mag.calibration;
  add("hard_iron_x", c.hard_iron_tesla.x(), "T");
  add("hard_iron_y", c.hard_iron_tesla.y(), "T");
  add("soft_iron_w11", c.soft_iron(0, 0), "-");
  add("soft_iron_w12", c.soft_iron(0, 1), "-");
  add("soft_iron_w22", c.soft_iron(1, 1), "-");
  add("field_horizontal", c.field_tesla, "T");
  if (o.mag_fitted && r.mag.covariance) {
    const Eigen::MatrixXd& cov = *r.mag.covariance;
    for (std::size_t i = 0; i < r.mag.parameter_names.size(); ++i) {
      const std::string& name = r.mag.parameter_names[i];
      const double sigma =
          std::sqrt(cov(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)));
      // The hard-iron and field coordinates are in tesla: their 95 % interval is value -+ 1.96 s.
      double value = kNaN;
      if (name == "hard_iron_x") value = c.hard_iron_tesla.x();
      if (name == "hard_iron_y") value = c.hard_iron_tesla.y();
      if (name == "field") value = c.field_tesla;
      if (std::isfinite(value)) {
        interval(name == "field" ? "field_horizontal" : name, value - 1.96 * sigma,
                 value + 1.96 * sigma);
      }
    }
  }
  if (r.lever) {
    add("x_c", r.lever->x_c_m, "m");
    add("lateral_accel_bias", r.lever->b_y_mps2, "m/s^2");
    if (std::isfinite(r.lever->x_c_ci95_low_m)) {
      interval("x_c", r.lever->x_c_ci95_low_m, r.lever->x_c_ci95_high_m);
    }
    if (r.lever->covariance) {
      const double sigma = std::sqrt((*r.lever->covariance)(1, 1));
      interval("lateral_accel_bias", r.lever->b_y_mps2 - 1.96 * sigma,
               r.lever->b_y_mps2 + 1.96 * sigma);
    }
  }
  // The joint smoother's globals (heading offset, x_c, mounting, GPS latency, ...) with their
  // 95 % intervals where its covariance was computed; the globals it held fixed are left out.
  for (const solvers::JointGlobalEstimate& g : r.joint.globals) {
    if (!g.estimated) continue;
    add("joint_" + g.name, g.value, g.unit);
    if (g.sigma > 0.0 && std::isfinite(g.ci95_low) && std::isfinite(g.ci95_high)) {
      interval("joint_" + g.name, g.ci95_low, g.ci95_high);
    }
  }
  add("accel_bias_segments", static_cast<double>(r.speed.biases.size()), "-");
}

// ---- Figures -----------------------------------------------------------------------------------

// The figures of the evaluation's files (outage.csv: 15, holdout.csv: 18); every other figure
// needs only the closed form's and the optimisation's files and is drawn while the evaluation
// runs (FigureDrawing).
constexpr const char* kEvaluationFigures = "15,18";

// One run of the plotting script on `dir` with `args`, its output into `log_path`: the first of
// `candidates` that has matplotlib and numpy (the script's exit status 3; 127: no such
// interpreter) draws, with no probe process before it.
struct PlotRun {
  std::string python;
  int code = -1;  // nav_plot.py: 0 every figure drawn, 1 some skipped, 3 no matplotlib
};
PlotRun RunPlotScript(const std::vector<std::string>& candidates, const std::string& script,
                      const std::string& dir, const std::string& args,
                      const std::string& log_path) {
  PlotRun run;
  for (const std::string& candidate : candidates) {
    run.python = candidate;
    const std::string command = "\"" + candidate + "\" \"" + script + "\" \"" + dir + "\" " + args +
                                " > \"" + log_path + "\" 2>&1";
    const int status = std::system(command.c_str());
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (run.code != 3 && run.code != 127) break;
  }
  return run;
}

// The figures by one background process: Start launches it on the solution's files (one worker
// beside the evaluation's solves), and it draws every figure but kEvaluationFigures while the
// evaluation runs; Finish (once the evaluation's files are written) tells it to draw those too,
// waits for it and collects what was drawn from figures.log.
class FigureDrawing {
 public:
  FigureDrawing(RunData& d, const std::string& dir) : d_(d), dir_(dir) {}
  ~FigureDrawing() {
    if (!plot_.valid()) return;  // never leave the process behind: it stops without the rest
    Tell("stop");
    plot_.wait();
  }

  void Start() {
    const RunOptions& options = *d_.options;
    if (!options.figures) {
      d_.figures_message = "figures were switched off (--figures false)";
      return;
    }
    script_ = run::FindPlotScript(options);
    if (script_.empty()) {
      d_.figures_message =
          "the plotting script tools/plot/nav_plot.py was not found next to the nav executable "
          "or in the installed share folder (give --plot-script PATH)";
      return;
    }
    // A pyenv or venv python3 on PATH often lacks matplotlib; Debian's /usr/bin/python3 with
    // python3-matplotlib has it.
    const std::vector<std::string> candidates =
        options.python.empty() ? std::vector<std::string>{"python3", "/usr/bin/python3"}
                               : std::vector<std::string>{options.python};
    const std::string args = std::string("--jobs 1 --defer ") + kEvaluationFigures +
                             " --wait-for \"" + GoFile() + "\" --writer " +
                             std::to_string(static_cast<long>(getpid()));
    const std::string log = (fs::path(dir_) / "figures.log").string();
    plot_ = std::async(std::launch::async, [this, candidates, args, log] {
      return RunPlotScript(candidates, script_, dir_, args, log);
    });
  }
  bool Running() const { return plot_.valid(); }

  void Finish(Progress& progress) {
    if (!plot_.valid()) return;
    Tell("draw");
    const PlotRun run = plot_.get();
    std::error_code ignored;
    fs::remove(GoFile(), ignored);
    std::ifstream log((fs::path(dir_) / "figures.log").string());
    std::string line, last;
    while (std::getline(log, line)) {
      if (StartsWith(line, "wrote ")) {
        d_.figures_written.push_back(line.substr(6));
      } else if (!line.empty()) {
        last = line;
        progress.Verbose("plot: " + line);
      }
    }
    d_.files.push_back("figures.log");
    if ((run.code == 3 || run.code == 127) && d_.options->python.empty()) {
      d_.figures_message =
          "no python3 with matplotlib and numpy was found (tried python3 on PATH and "
          "/usr/bin/python3). Install them (Debian: apt-get install python3-matplotlib "
          "python3-numpy, or tools/install_deps.sh) or give --python PATH, then run again";
    } else if (run.code == 1 && !d_.figures_written.empty()) {
      d_.figures_message = std::to_string(std::size_t{18} - d_.figures_written.size()) +
                           " figures could not be drawn (their inputs are absent, e.g. without a "
                           "circles recording); figures.log names them: " +
                           last;
    } else if (run.code != 0) {
      d_.figures_message = "the plotting script failed (" + run.python + " " + script_ +
                           "): " + last +
                           ". Install python3 and matplotlib (Debian: apt-get install python3 "
                           "python3-matplotlib python3-numpy, or tools/install_deps.sh); "
                           "figures.log has the details";
    }
  }

 private:
  std::string GoFile() const { return (fs::path(dir_) / ".figures-go").string(); }
  // The word the waiting process reads, complete when it sees the file (written, then renamed).
  void Tell(const std::string& word) const {
    const std::string temp = GoFile() + ".part";
    std::ofstream(temp) << word << "\n";
    std::error_code ignored;
    fs::rename(temp, GoFile(), ignored);
  }

  RunData& d_;
  std::string dir_, script_;
  std::future<PlotRun> plot_;
};

// The exports written again once the evaluation is done: into a scratch folder, then each file
// renamed over the earlier one (a rename replaces it at once, so the background plotting process
// never reads a half-written file). The list of files is the second writing's.
void RewriteExports(RunData& d, const std::string& dir, std::size_t files_before) {
  const fs::path scratch = fs::path(dir) / ".exports";
  fs::remove_all(scratch);
  d.files.resize(files_before);
  run::WriteExports(d, scratch.string());
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(scratch)) {
    if (!entry.is_regular_file()) continue;
    const fs::path target = fs::path(dir) / fs::relative(entry.path(), scratch);
    fs::create_directories(target.parent_path());
    fs::rename(entry.path(), target);
  }
  fs::remove_all(scratch);
}

std::string Seconds(double s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << s;
  return out.str();
}

std::string TempFolderFor(const fs::path& out) {
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  for (int i = 0;; ++i) {
    const fs::path candidate =
        parent / ("." + out.filename().string() + ".incomplete-" + std::to_string(i));
    if (!fs::exists(candidate)) return candidate.string();
  }
}

// The output folder may be replaced only when it is absent, empty or an earlier nav run's.
void CheckReplaceable(const fs::path& out) {
  if (!fs::exists(out)) return;
  if (!fs::is_directory(out)) {
    throw Error("--out " + out.string() + " exists and is not a folder: choose another --out");
  }
  if (fs::is_empty(out) || fs::exists(out / "nav-run.txt")) return;
  throw Error("--out " + out.string() +
              " exists and holds files that nav run did not write: choose another --out or "
              "remove the folder");
}

void RunStages(RunData& d, const std::string& dir, Progress& progress) {
  const RunOptions& options = *d.options;
  SavedCalibration saved;

  // 1. Load.
  progress.Begin("load calibration");
  if (!options.calibration_logs.empty()) {
    RequireFilesExist(options.calibration_logs, "--calibration");
    d.circles = LoadDrive(options.calibration_logs,
                          WithSegment(options.load, options.segments.calibration));
    d.has_circles = true;
    if (d.circles.imu.empty()) {
      throw Error("the calibration recording (" + options.calibration_logs.front() +
                  ") has no IMU samples: give the circles log that holds the VN-100 data "
                  "(nav inspect shows what a log holds)");
    }
    const closed_form::ImuArrays c =
        closed_form::ExtractImu(d.circles.imu, d.circles.imu.samples.front().time_ns);
    if (!c.HasMag()) {
      throw Error("the calibration recording (" + options.calibration_logs.front() +
                  ") has no magnetometer samples: the circles must be recorded with the VN-100's "
                  "magnetometer ($VNYMR or a MagneticField topic); nav inspect shows its streams");
    }
    RequireTurning(c, "the calibration recording (" + options.calibration_logs.front() + ")");
    progress.End(std::to_string(d.circles.imu.size()) + " IMU samples, " +
                 std::to_string(d.circles.metadata.warnings.size()) + " warnings");
  } else if (!options.calibration_file.empty()) {
    saved = ReadCalibrationFile(options.calibration_file);
    progress.End("calibration from " + options.calibration_file);
  } else {
    progress.End("none: the magnetometer is calibrated from the drive alone");
  }
  // No circles and no calibration file: both pipelines calibrate on the drive's own samples.
  const bool drive_only = !d.has_circles && options.calibration_file.empty();
  progress.Begin("load drive");
  RequireFilesExist(options.drive_logs, "--drive");
  d.drive = LoadDrive(options.drive_logs, WithSegment(options.load, options.segments.drive));
  if (d.drive.imu.size() < 2) {
    throw Error("the drive (" + options.drive_logs.front() +
                ") has no IMU samples: nav run needs the VN-100's accelerometer and gyro on the "
                "drive (give the IMU file too when IMU and GPS are separate files)");
  }
  std::size_t fixes = 0;
  for (const GpsFix& f : d.drive.gps.fixes) {
    fixes += std::isfinite(f.latitude_deg) && std::isfinite(f.longitude_deg) ? 1 : 0;
  }
  if (fixes < 2) {
    throw Error("the drive (" + options.drive_logs.front() +
                ") has no GPS fix: nav run aligns and judges every estimate against GPS. Give "
                "the GPS file of the drive too (repeat --drive), choose the topic with "
                "--gps-topic, or check the puck had a fix (GGA quality > 0)");
  }
  progress.End(std::to_string(d.drive.imu.size()) + " IMU samples, " + std::to_string(fixes) +
               " GPS fixes, " + std::to_string(d.drive.metadata.warnings.size()) + " warnings");

  // 2. Closed form.
  progress.Begin("closed-form pipeline");
  closed_form::ClosedFormOptions cf_options = options.closed_form;
  if (!d.has_circles && !drive_only) cf_options.given_calibration = saved.closed_form;
  closed_form::ClosedFormPipeline(cf_options)
      .Run(d.has_circles ? &d.circles
           : drive_only  ? &d.drive
                         : nullptr,
           d.drive, &d.closed_form);
  d.closed_form_metrics = metrics::EvaluateClosedForm(d.closed_form, options.metrics);
  // The closed form's files are written on a second thread while the Ceres problems run (which
  // only read d.closed_form); joined before anything else reads or changes it.
  std::future<std::vector<std::string>> closed_form_files =
      std::async(std::launch::async, [&d, &dir] {
        return metrics::WriteClosedFormFiles(d.closed_form, d.closed_form_metrics,
                                             (fs::path(dir) / "closed_form").string());
      });
  progress.End(std::to_string(d.closed_form.warnings.size()) + " warnings, x_c (mean) " +
               run::Number(d.closed_form.lever_arm.x_c_m) + " m");

  // 3. Optimisation.
  progress.Begin("optimisation (Ceres)");
  Optimise(d, d.has_circles || drive_only ? nullptr : &saved, progress);
  progress.End("heading offset " +
               run::Number(d.optimised.result.joint.Global(solvers::JointGlobal::kHeadingOffset) *
                           kDegPerRad) +
               " deg, GPS error " + d.optimised.result.gps_error_model.Brief());
  for (const std::string& path : closed_form_files.get()) {
    d.files.push_back(fs::relative(path, dir).string());
  }

  // 4. The solution's files, and their figures drawn by a background process while the
  // evaluation runs (the evaluation's own files follow it, and their figures).
  progress.Begin("exports");
  const std::size_t files_before = d.files.size();
  run::WriteExports(d, dir);
  FigureDrawing figures(d, dir);
  figures.Start();
  progress.End(std::to_string(d.files.size()) + " files" +
               (figures.Running() ? "; figures started" : ""));
  // Threads for the evaluation's solves: all of them, beside the one plotting process (which
  // takes its share while it runs; then the solves have both cores).
  const int threads = std::max(1, options.threads);

  // 5. Evaluation: GPS outages, held out, comparison.
  progress.Begin("GPS-outage re-solves");
  if (options.outage_solves) {
    OutageStage(d, progress, threads);
    progress.End(std::to_string(d.optimised.outage_solves) + " joint-smoother solves");
  } else {
    progress.End("skipped (--outage-solves false)");
  }
  // The comparison's solve on a second thread while the held-out evaluation runs (both read the
  // closed form and the optimisation only; the held-out one writes d.optimised.holdout, which the
  // comparison's rows take after both).
  std::future<pipeline::ComparisonTable> table = std::async(
      threads > 1 ? std::launch::async : std::launch::deferred, [&d] { return CompareTable(d); });
  progress.Begin("held-out evaluation");
  if (options.holdout) {
    HoldoutStage(d, cf_options, d.has_circles ? &d.circles : drive_only ? &d.drive : nullptr);
    const pipeline::ComparisonTable& rows = d.optimised.holdout->table;
    auto optimised = [&rows](const char* metric) {
      const pipeline::ComparisonRow* row = rows.Find("holdout", metric);
      return run::Number(row != nullptr ? row->optimised : kNaN);
    };
    progress.End("GPS withheld from " + run::Number(d.optimised.holdout->split_s) + " s: heading " +
                 optimised("heading_rms") + " deg, position RMS " + optimised("position_rms") +
                 " m (optimised)");
  } else {
    progress.End("skipped (--holdout false)");
  }
  progress.Begin("comparison");
  Compare(d, table.get());
  Constants(d);
  progress.End(std::to_string(d.comparison.size()) + " metrics compared");

  // 6. The evaluation's files, the remaining figures, the report.
  progress.Begin("evaluation exports");
  RewriteExports(d, dir, files_before);
  progress.End(std::to_string(d.files.size()) + " files");
  progress.Begin("figures");
  figures.Finish(progress);
  progress.End(d.figures_message.empty() ? std::to_string(d.figures_written.size()) + " figures"
                                         : "MISSING: " + d.figures_message);
  progress.Begin("report");
  run::WriteReport(d, dir, progress.timings());
  progress.End("report.html");
}

}  // namespace

solvers::MagCalibration2d FromSaved(const SavedCalibration& s) {
  solvers::MagCalibration2d c;
  c.hard_iron_tesla = Eigen::Vector2d(s.hard_iron_x_tesla, s.hard_iron_y_tesla);
  c.soft_iron << s.w11, s.w12, s.w12, s.w22;
  c.field_tesla = s.field_tesla;
  return c;
}

pipeline::OptimiseResult RunWithCalibrationFile(const SavedCalibration& saved, const Drive& drive,
                                                pipeline::OptimiseSettings settings) {
  settings.given_constants = saved.joint;
  return pipeline::RunOptimisePipeline(FromSaved(saved), drive, settings);
}

void RunPipeline(const RunOptions& options, std::ostream& log, RunData* results) {
  if (options.drive_logs.empty()) throw Error("nav run needs --drive (see nav run --help)");
  if (options.holdout) pipeline::CheckHoldoutSplit(options.holdout_split);
  const fs::path out = fs::path(options.out_dir);
  CheckReplaceable(out);
  const std::string temp = TempFolderFor(out);
  fs::create_directories(temp);
  RunData data;
  data.options = &options;
  Progress progress(log, options.verbosity, 11);
  try {
    RunStages(data, temp, progress);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);  // nothing half-written stays behind
    throw;
  }
  if (fs::exists(out)) fs::remove_all(out);
  fs::rename(temp, out);
  double total = 0.0;
  for (const Progress::Timing& t : progress.timings()) total += t.seconds;
  if (options.verbosity >= 0) {
    log << "\nDone in " << Seconds(total) << " s. Results in " << out.string() << "/:\n"
        << "  report.html          the report (open it in a browser)\n"
        << "  comparison.csv       closed-form vs optimised vs onboard on every metric\n"
        << "  calibration.cfg      the calibration, for nav run --calibration-file\n"
        << "  closed_form/         the closed-form series (docs/closed-form.md)\n"
        << "  optimised/           the optimised series, TUM and residuals\n"
        << "  trajectories.geojson GPS, closed-form and optimised tracks (WGS84)\n"
        << "  figures/             " << data.figures_written.size() << " PNG figures"
        << (data.figures_message.empty() ? "" : " (MISSING: " + data.figures_message + ")") << "\n";
  }
  if (results) {
    data.options = nullptr;
    *results = std::move(data);
  }
}

}  // namespace nav::cli
